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

json checkJson(storage::Store& store, const storage::CheckRow& check) {
  json doc = json::object();
  if (check.state == storage::CheckState::Succeeded && check.report_json)
    doc = json::parse(*check.report_json);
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
