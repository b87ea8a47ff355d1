#include "api/Checks.h"

namespace towerscan::api {

using nlohmann::json;

std::string scanLink(storage::Id id) {
  return "/api/v1/scans/" + std::to_string(id);
}
std::string jobLink(storage::Id id) {
  return "/api/v1/jobs/" + std::to_string(id);
}
std::string checkLink(storage::Id id) {
  return "/api/v1/assembly-checks/" + std::to_string(id);
}

std::string scanChecksLink(storage::Id scan_id) {
  return "/api/v1/assembly-checks?scan_id=" + std::to_string(scan_id);
}

json segmentRef(const storage::ScanRow& scan) {
  return {{"tower", scan.tower},
          {"segment", scan.segment},
          {"order", scan.order ? json(*scan.order) : json(nullptr)}};
}

json checkSegments(storage::Store& store, const storage::CheckRow& check) {
  json segments = json::object();
  for (const auto& [side, id] :
       {std::pair{"upper", check.upper_scan}, std::pair{"lower", check.lower_scan}}) {
    if (const auto scan = store.scan(id)) segments[side] = segmentRef(*scan);
  }
  return segments;
}

json checkSummary(storage::Store& store, const storage::CheckRow& check) {
  json summary = {{"id", check.id},
                  {"state", storage::checkStateName(check.state)},
                  {"upper_scan", check.upper_scan},
                  {"lower_scan", check.lower_scan},
                  {"tolerance_mm", check.tolerance_mm},
                  {"automatic", check.automatic},
                  {"kind", check.automatic ? "automatic" : "manual"},
                  {"current", check.current},
                  {"segments", checkSegments(store, check)},
                  {"created_at", check.created_at},
                  {"links", {{"self", checkLink(check.id)}}}};
  if (check.report_json) {
    const json report = json::parse(*check.report_json);
    summary["max_error_mm"] = report.value("max_error_mm", 0.0);
    summary["within_tolerance"] = report.value("within_tolerance", false);
  }
  if (check.error) summary["error"] = *check.error;
  return summary;
}

json checkJson(storage::Store& store, const storage::CheckRow& check) {
  json doc = json::object();
  if (check.state == storage::CheckState::Succeeded && check.report_json) {
    doc = json::parse(*check.report_json);
    // Ids are integers everywhere: the report stores each face's scan as its text.
    for (const auto& [side, id] :
         {std::pair{"upper", check.upper_scan}, std::pair{"lower", check.lower_scan}}) {
      if (doc.contains(side) && doc[side].is_object()) doc[side]["scan"] = id;
    }
  }
  doc["id"] = check.id;
  doc["state"] = storage::checkStateName(check.state);
  doc["upper_scan"] = check.upper_scan;
  doc["lower_scan"] = check.lower_scan;
  if (!doc.contains("tolerance_mm")) doc["tolerance_mm"] = check.tolerance_mm;
  doc["automatic"] = check.automatic;
  doc["kind"] = check.automatic ? "automatic" : "manual";
  doc["current"] = check.current;
  doc["created_at"] = check.created_at;
  doc["finished_at"] = check.finished_at ? json(*check.finished_at) : json(nullptr);
  if (check.error) doc["error"] = *check.error;
  doc["segments"] = checkSegments(store, check);
  if (check.state == storage::CheckState::Pending) {
    json waiting = json::array();
    for (const storage::Id id : {check.upper_scan, check.lower_scan}) {
      if (!store.analysis(id)) waiting.push_back(id);
    }
    doc["waiting_for_scans"] = waiting;
  }
  doc["links"] = {{"self", checkLink(check.id)},
                  {"upper_scan", scanLink(check.upper_scan)},
                  {"lower_scan", scanLink(check.lower_scan)}};
  return doc;
}

}  // namespace towerscan::api
