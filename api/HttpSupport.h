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

/// Throws ApiError(status, detail).
[[noreturn]] void fail(int status, const std::string& detail);

/// The positive integer id in path capture `index`; 404 otherwise.
[[nodiscard]] storage::Id idParam(const httplib::Request& req, std::size_t index = 1);

/// The {tower} path segment, percent-decoded from the raw target.
[[nodiscard]] std::string towerParam(const httplib::Request& req);

[[nodiscard]] std::optional<std::string> param(const httplib::Request& req, const char* key);

/// Query integer `key` in [lo, hi], or `fallback` when absent; 400 otherwise.
[[nodiscard]] std::int64_t intParam(const httplib::Request& req, const char* key,
                                    std::int64_t fallback, std::int64_t lo, std::int64_t hi);

/// The scan row; 404 when it does not exist.
storage::ScanRow requireScan(storage::Store& store, storage::Id id);

/// "scan N is not analysed yet (job M is failed: …)".
[[nodiscard]] std::string notAnalysedDetail(storage::Store& store, storage::Id scan_id);

/// The scan's stored analysis; 404 for no scan, 409 while not analysed.
[[nodiscard]] service::StoredAnalysis requireAnalysis(storage::Store& store, storage::Id scan_id);

}  // namespace towerscan::api
