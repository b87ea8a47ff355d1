#include "service/Checks.h"

#include "engine/core/Error.h"
#include "service/ReportJson.h"
#include "service/StoredAnalysis.h"

#include <nlohmann/json.hpp>

#include <sstream>

namespace towerscan::service {
namespace {

// The scan's stored design x hint ("x,y,z"), if any.
std::optional<Eigen::Vector3d> designX(storage::Store& store, storage::Id scan_id) {
  const auto scan = store.scan(scan_id);
  if (!scan || !scan->design_x) return std::nullopt;
  return parseDesignX(*scan->design_x);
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

storage::CheckRow runCheck(storage::Store& store, const storage::CheckRow& check,
                           const engine::AnalysisParams& params,
                           const engine::Execution& execution) {
  const auto upper_text = store.analysis(check.upper_scan);
  const auto lower_text = store.analysis(check.lower_scan);
  if (!upper_text || !lower_text) {
    // A scan whose last job failed or was cancelled gets no analysis until a retry (which
    // runs the check again): fail the check now rather than leave it pending for ever.
    for (const auto& [id, analysis] : {std::pair{check.upper_scan, upper_text.has_value()},
                                       std::pair{check.lower_scan, lower_text.has_value()}}) {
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
    const StoredAnalysis upper = parseStoredAnalysis(*upper_text, check.upper_scan);
    const StoredAnalysis lower = parseStoredAnalysis(*lower_text, check.lower_scan);
    // Segment N contributes its upper face, segment N+1 its lower face.
    if (!upper.upper) {
      throw engine::Error("assembly", scanName(store, check.upper_scan) + " has no upper end face" +
                                          (upper.lower ? swapHint(true) : ""));
    }
    if (!lower.lower) {
      throw engine::Error("assembly", scanName(store, check.lower_scan) + " has no lower end face" +
                                          (lower.upper ? swapHint(false) : ""));
    }
    engine::FaceAnalysis upper_face = *upper.upper;
    engine::FaceAnalysis lower_face = *lower.lower;
    loadFaceSample(store, check.upper_scan, "upper", upper_face);
    loadFaceSample(store, check.lower_scan, "lower", lower_face);
    engine::AssemblyContext context;
    context.upper_design_x = designX(store, check.upper_scan);
    context.lower_design_x = designX(store, check.lower_scan);
    if (lower.upper) {
      // N+1's height from its own two faces, for the lean at its top.
      context.next_height_mm =
          (lower.upper->frame.origin_mm - lower_face.frame.origin_mm).dot(lower_face.frame.z_axis);
    }
    const engine::AssemblyReport report =
        engine::checkAssembly(upper_face, lower_face, assemblyParams(check), context);
    const nlohmann::json doc = checkReportJson(upper.summary, upper_face, lower.summary, lower_face,
                                               report, params, execution);
    store.finishCheck(check.id, doc.dump());
  } catch (const engine::Error& e) {
    store.failCheck(check.id, e.what());
  } catch (const nlohmann::json::exception& e) {
    store.failCheck(check.id, std::string("stored analysis is unreadable: ") + e.what());
  }
  return store.check(check.id).value_or(check);
}

double towerTolerance(storage::Store& store, const std::string& tower, double default_mm) {
  const auto row = store.tower(tower);
  return row && row->tolerance_mm ? *row->tolerance_mm : default_mm;
}

void createAutomaticChecks(storage::Store& store, storage::Id scan_id, double default_tolerance_mm,
                           const CheckLog& log) {
  for (const auto& [upper, lower] : store.adjacentPairs(scan_id)) {
    if (!store.checkExists(upper, lower)) {
      // The tower's tolerance as it is when the check is created (both scans are of it).
      const auto scan = store.scan(upper);
      const double tolerance =
          scan ? towerTolerance(store, scan->tower, default_tolerance_mm) : default_tolerance_mm;
      const storage::Id id = store.createCheck(upper, lower, tolerance, true);
      if (log)
        log("assembly check " + std::to_string(id) + " created for scans " + std::to_string(upper) +
            " and " + std::to_string(lower));
    }
  }
}

void runUnfinishedChecks(storage::Store& store, storage::Id scan_id,
                         const engine::AnalysisParams& params, const engine::Execution& execution,
                         const CheckLog& log) {
  for (const auto& check : store.unfinishedChecks(scan_id)) {
    const auto done = runCheck(store, check, params, execution);
    if (log)
      log("assembly check " + std::to_string(done.id) + " " +
          std::string(storage::checkStateName(done.state)));
  }
}

}  // namespace towerscan::service
