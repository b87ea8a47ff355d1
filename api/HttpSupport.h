#pragma once
/// Small helpers shared by the HTTP handlers: JSON and problem answers, path and query
/// parameters, and the lookups every scan route starts with. Failures throw ApiError,
/// which api/Middleware.cpp turns into application/problem+json.

#include "api/Problem.h"
#include "storage/Store.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace towerscan::service {
struct StoredAnalysis;
}  // namespace towerscan::service

namespace towerscan::api {

/// Serialises client-supplied text safely: invalid UTF-8 is replaced, never thrown on.
[[nodiscard]] std::string dumpJson(const nlohmann::json& doc);

void sendJson(httplib::Response& res, int status, const nlohmann::json& doc);
void sendProblem(httplib::Response& res, const Problem& problem);

/// Throws ApiError(status, detail, slug): the problem type is the status's own when `slug` is
/// empty (api/Problem.h).
[[noreturn]] void fail(int status, const std::string& detail, std::string_view slug = {});

/// The positive integer id in path capture `index`; 400 when it is not one, 404 when it is
/// too large to name a row.
[[nodiscard]] storage::Id idParam(const httplib::Request& req, std::size_t index = 1);

/// The {tower} path segment, percent-decoded from the raw target.
[[nodiscard]] std::string towerParam(const httplib::Request& req);

[[nodiscard]] std::optional<std::string> param(const httplib::Request& req, const char* key);

/// Query integer `key` in [lo, hi], or `fallback` when absent; 400 otherwise.
[[nodiscard]] std::int64_t intParam(const httplib::Request& req, const char* key,
                                    std::int64_t fallback, std::int64_t lo, std::int64_t hi);

/// The largest id a query parameter takes (ids are SQLite rowids).
inline constexpr std::int64_t kMaxId = (std::int64_t{1} << 62);

/// Query boolean `key` ("true" or "false"), or nullopt when absent; 400 otherwise.
[[nodiscard]] std::optional<bool> boolParam(const httplib::Request& req, const char* key);

/// Answers 200 with `content` and a strong ETag of its bytes, or 304 without a body when
/// If-None-Match names that ETag (or is "*").
void sendCached(const httplib::Request& req, httplib::Response& res, std::string content,
                const char* content_type);

/// The scan row; 404 when it does not exist.
storage::ScanRow requireScan(storage::Store& store, storage::Id id);

/// "scan N is not analysed yet (job M is failed: …)".
[[nodiscard]] std::string notAnalysedDetail(storage::Store& store, storage::Id scan_id);

/// The scan's stored analysis; 404 for no scan, 409 while not analysed.
[[nodiscard]] service::StoredAnalysis requireAnalysis(storage::Store& store, storage::Id scan_id);

}  // namespace towerscan::api
