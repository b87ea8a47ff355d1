#include "api/Checks.h"

#include "api/ReportJson.h"
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"

namespace towerscan::api {
namespace {

using nlohmann::json;

// The stored analysis, or nullopt while the scan is not analysed yet.
std::optional<json> storedAnalysis(storage::Store& store, storage::Id scan_id) {
  const auto text = store.analysis(scan_id);
  if (!text) return std::nullopt;
  return json::parse(*text);
}

// "scan 2 (T1 / S13)": the id the API knows it by and the names a user gave it.
std::string scanName(storage::Store& store, storage::Id id) {
  const auto scan = store.scan(id);
  const std::string name = "scan " + std::to_string(id);
  return scan ? name + " (" + scan->tower + " / " + scan->segment + ")" : name;
}

std::string swapHint(bool upper_missing) {
  return upper_missing ? " (only a lower one): is it segment N+1? swap the two scans"
                       : " (only an upper one): is it segment N? swap the two scans";
}

}  // namespace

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

storage::CheckRow runCheck(storage::Store& store, const storage::CheckRow& check,
                           const engine::AnalysisParams& params) {
  const auto upper = storedAnalysis(store, check.upper_scan);
  const auto lower = storedAnalysis(store, check.lower_scan);
  if (!upper || !lower) {
    // A scan whose last job failed or was cancelled gets no analysis until a retry (which
    // runs the check again): fail the check now rather than leave it pending for ever.
    for (const auto& [id, analysis] : {std::pair{check.upper_scan, upper.has_value()},
                                       std::pair{check.lower_scan, lower.has_value()}}) {
      const auto job = analysis ? std::nullopt : store.latestJobOfScan(id);
      if (job &&
          (job->state == storage::JobState::Failed || job->state == storage::JobState::Cancelled)) {
        store.failCheck(check.id, "scan " + std::to_string(id) + " could not be analysed: job " +
                                      std::to_string(job->id) + " is " +
                                      std::string(storage::jobStateName(job->state)) +
                                      (job->error ? ": " + *job->error : std::string()));
        return store.check(check.id).value_or(check);
      }
    }
    return check;
  }
  try {
    // Segment N contributes its upper face, segment N+1 its lower face.
    if (upper->at("upper").is_null()) {
      throw engine::Error("assembly", scanName(store, check.upper_scan) + " has no upper end face" +
                                          (upper->at("lower").is_null() ? "" : swapHint(true)));
    }
    if (lower->at("lower").is_null()) {
      throw engine::Error("assembly", scanName(store, check.lower_scan) + " has no lower end face" +
                                          (lower->at("upper").is_null() ? "" : swapHint(false)));
    }
    const engine::FaceAnalysis upper_face = faceFromJson(upper->at("upper"));
    const engine::FaceAnalysis lower_face = faceFromJson(lower->at("lower"));
    engine::AssemblyParams assembly;
    assembly.tolerance_mm = check.tolerance_mm;
    const engine::AssemblyReport report = engine::checkAssembly(upper_face, lower_face, assembly);
    // "scan" is the scan id here, where the CLI has the file path.
    const json doc = checkReportJson(
        scanSummaryFromJson(std::to_string(check.upper_scan), *upper), upper_face,
        scanSummaryFromJson(std::to_string(check.lower_scan), *lower), lower_face, report, params);
    store.finishCheck(check.id, doc.dump());
  } catch (const engine::Error& e) {
    store.failCheck(check.id, e.what());
  } catch (const json::exception& e) {
    store.failCheck(check.id, std::string("stored analysis is unreadable: ") + e.what());
  }
  return store.check(check.id).value_or(check);
}

json checkJson(storage::Store& store, const storage::CheckRow& check) {
  json doc = json::object();
  if (check.state == "succeeded" && check.report_json) doc = json::parse(*check.report_json);
  doc["id"] = check.id;
  doc["state"] = check.state;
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
  if (check.state == "pending") {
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
