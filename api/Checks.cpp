#include "api/Checks.h"

#include "api/ReportJson.h"
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"

#include <sstream>

namespace towerscan::api {
namespace {

using nlohmann::json;

// The stored analysis, or nullopt while the scan is not analysed yet.
std::optional<json> storedAnalysis(storage::Store& store, storage::Id scan_id) {
  const auto text = store.analysis(scan_id);
  if (!text) return std::nullopt;
  return json::parse(*text);
}

// The scan's stored design x hint ("x,y,z"), if any.
std::optional<Eigen::Vector3d> designX(storage::Store& store, storage::Id scan_id) {
  const auto scan = store.scan(scan_id);
  if (!scan || !scan->design_x) return std::nullopt;
  return parseDesignX(*scan->design_x);
}

// The face's picture sample: the correspondence matches it (walls and ribs).
void loadSample(storage::Store& store, storage::Id scan_id, const char* side,
                engine::FaceAnalysis& face) {
  const auto xy = store.faceSample(scan_id, side);
  if (!xy) return;
  for (std::size_t i = 0; i + 1 < xy->size(); i += 2)
    face.sample_mm.emplace_back((*xy)[i], (*xy)[i + 1]);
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

std::optional<Eigen::Vector3d> parseDesignX(const std::string& text) {
  Eigen::Vector3d v;
  char c1 = 0;
  char c2 = 0;
  std::istringstream in(text);
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !in.eof() ||
      !v.allFinite() || !(v.norm() > 0.0))
    return std::nullopt;
  return v;
}

engine::AssemblyParams assemblyParams(const storage::CheckRow& check) {
  engine::AssemblyParams params;
  params.tolerance_mm = check.tolerance_mm;
  params.mode = check.mode == "site" ? engine::PlacementMode::Site : engine::PlacementMode::Seated;
  params.rule = check.rule == "minimax_corners"       ? engine::SeatingRule::MinimaxCorners
                : check.rule == "centroid_long_sides" ? engine::SeatingRule::CentroidLongSides
                                                      : engine::SeatingRule::LeastSquaresCorners;
  params.joint.contact_gap_mm = check.contact_gap_mm;
  return params;
}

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
                           const engine::AnalysisParams& params,
                           const engine::Execution& execution) {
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
    engine::FaceAnalysis upper_face = faceFromJson(upper->at("upper"));
    engine::FaceAnalysis lower_face = faceFromJson(lower->at("lower"));
    loadSample(store, check.upper_scan, "upper", upper_face);
    loadSample(store, check.lower_scan, "lower", lower_face);
    engine::AssemblyContext context;
    context.upper_design_x = designX(store, check.upper_scan);
    context.lower_design_x = designX(store, check.lower_scan);
    if (!lower->at("upper").is_null()) {
      // N+1's height from its own two faces, for the lean at its top.
      const engine::FaceAnalysis top = faceFromJson(lower->at("upper"));
      context.next_height_mm =
          (top.frame.origin_mm - lower_face.frame.origin_mm).dot(lower_face.frame.z_axis);
    }
    const engine::AssemblyReport report =
        engine::checkAssembly(upper_face, lower_face, assemblyParams(check), context);
    // "scan" is the scan id here, where the CLI has the file path.
    const json doc =
        checkReportJson(scanSummaryFromJson(std::to_string(check.upper_scan), *upper), upper_face,
                        scanSummaryFromJson(std::to_string(check.lower_scan), *lower), lower_face,
                        report, params, execution);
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
