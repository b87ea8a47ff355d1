// Eigen before httplib.h, whose <resolv.h> defines the macro _res, a parameter name in Eigen.
#include "service/StoredAnalysis.h"

#include "api/HttpSupport.h"

#include "api/Text.h"

#include <stdexcept>

namespace towerscan::api {

using nlohmann::json;
using storage::Id;

// Client text (names, paths) may be any bytes: never let dump() throw on it.
std::string dumpJson(const json& doc) {
  return doc.dump(-1, ' ', false, json::error_handler_t::replace);
}

void sendJson(httplib::Response& res, int status, const json& doc) {
  res.status = status;
  res.set_content(dumpJson(doc), "application/json");
}

void sendProblem(httplib::Response& res, const Problem& problem) {
  res.status = problem.status;
  res.set_content(dumpJson(problem.toJson()), kProblemContentType);
}

[[noreturn]] void fail(int status, const std::string& detail) {
  throw ApiError(status, detail);
}

Id idParam(const httplib::Request& req, std::size_t index) {
  const std::string text = req.matches[index];
  try {
    std::size_t used = 0;
    const long long value = std::stoll(text, &used);
    if (used == text.size() && value > 0) return value;
  } catch (const std::exception&) {
    // Out of range: no such id.
  }
  fail(404, "no resource with id " + text);
}

// The {tower} path segment, decoded from the raw target so that names holding '/' or
// ".." arrive intact.
std::string towerParam(const httplib::Request& req) {
  std::string_view target = req.target;
  target = target.substr(0, target.find('?'));
  constexpr std::string_view prefix = "/api/v1/towers/";
  if (target.substr(0, prefix.size()) != prefix) fail(404, "no such tower");
  target.remove_prefix(prefix.size());
  const std::size_t slash = target.rfind('/');
  const auto decoded = percentDecode(target.substr(0, slash));
  if (!decoded) fail(400, "the tower name in the path has a malformed %-escape");
  return *decoded;
}

std::optional<std::string> param(const httplib::Request& req, const char* key) {
  if (!req.has_param(key)) return std::nullopt;
  return req.get_param_value(key);
}

std::int64_t intParam(const httplib::Request& req, const char* key, std::int64_t fallback,
                      std::int64_t lo, std::int64_t hi) {
  const auto text = param(req, key);
  if (!text) return fallback;
  try {
    std::size_t used = 0;
    const long long value = std::stoll(*text, &used);
    if (used == text->size() && value >= lo && value <= hi) return value;
  } catch (const std::exception&) {
    // Reported below.
  }
  fail(400, std::string(key) + " must be an integer from " + std::to_string(lo) + " to " +
                std::to_string(hi));
}

storage::ScanRow requireScan(storage::Store& store, Id id) {
  auto scan = store.scan(id);
  if (!scan) fail(404, "scan " + std::to_string(id) + " does not exist");
  return *scan;
}

std::string notAnalysedDetail(storage::Store& store, Id scan_id) {
  std::string detail = "scan " + std::to_string(scan_id) + " is not analysed yet";
  if (const auto job = store.latestJobOfScan(scan_id)) {
    detail += " (job " + std::to_string(job->id) + " is " +
              std::string(storage::jobStateName(job->state));
    if (job->error) detail += ": " + *job->error;
    detail += ")";
  }
  return detail;
}

service::StoredAnalysis requireAnalysis(storage::Store& store, Id scan_id) {
  requireScan(store, scan_id);
  auto analysis = service::loadStoredAnalysis(store, scan_id);
  if (!analysis) fail(409, notAnalysedDetail(store, scan_id));
  return std::move(*analysis);
}

}  // namespace towerscan::api
