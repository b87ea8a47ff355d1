// Eigen before httplib.h, whose <resolv.h> defines the macro _res, a parameter name in Eigen.
#include "service/StoredAnalysis.h"

#include "api/HttpSupport.h"

#include "api/Text.h"
#include "storage/Sha256.h"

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

[[noreturn]] void fail(int status, const std::string& detail, std::string_view slug) {
  throw ApiError(status, detail, slug);
}

Id idParam(const httplib::Request& req, std::size_t index) {
  const std::string text = req.matches[index];
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || text.find_first_not_of('0') == std::string::npos) {
    fail(400, "the id in the path must be a positive integer, not \"" + text + "\"");
  }
  try {
    return std::stoll(text);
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
  // The route's fixed text after {tower} ("/segments", "/erection/report.pdf"), as matched
  // on the decoded path; the tower is what the raw target holds before it, so that an
  // encoded "/" (%2F) stays part of the name.
  const std::size_t tower_end = prefix.size() + static_cast<std::size_t>(req.matches.length(1));
  const std::string_view suffix = req.matches.size() > 1 && tower_end <= req.path.size()
                                      ? std::string_view(req.path).substr(tower_end)
                                      : std::string_view();
  if (!target.ends_with(suffix)) fail(400, "the path's tower segment cannot be read");
  target.remove_suffix(suffix.size());
  const auto decoded = percentDecode(target);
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

std::optional<bool> boolParam(const httplib::Request& req, const char* key) {
  const auto text = param(req, key);
  if (!text) return std::nullopt;
  if (*text == "true") return true;
  if (*text == "false") return false;
  fail(400, std::string(key) + " must be true or false");
}

void sendCached(const httplib::Request& req, httplib::Response& res, std::string content,
                const char* content_type) {
  storage::Sha256 hash;
  hash.update(content);
  std::string etag(1, '"');
  etag.append(hash.hexDigest(), 0, 32).push_back('"');
  res.set_header("ETag", etag);
  // If-None-Match compares weakly (RFC 9110 13.1.2): W/ is ignored.
  const std::string header = req.get_header_value("If-None-Match");
  std::string_view rest = header;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    std::string_view tag = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    while (!tag.empty() && tag.front() == ' ') tag.remove_prefix(1);
    while (!tag.empty() && tag.back() == ' ') tag.remove_suffix(1);
    if (tag.substr(0, 2) == "W/") tag.remove_prefix(2);
    if (tag == "*" || tag == etag) {
      res.status = 304;
      return;
    }
  }
  res.status = 200;
  res.set_content(std::move(content), content_type);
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
  if (!analysis) fail(409, notAnalysedDetail(store, scan_id), "not-analysed");
  return std::move(*analysis);
}

}  // namespace towerscan::api
