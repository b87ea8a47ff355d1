#include "api/ScanJson.h"

#include "api/Checks.h"

namespace towerscan::api {
namespace {

using nlohmann::json;

json optionalJson(const std::optional<std::string>& v) {
  return v ? json(*v) : json(nullptr);
}

}  // namespace

json jobJson(const storage::JobRow& job) {
  json links = {{"self", jobLink(job.id)}, {"scan", scanLink(job.scan_id)}};
  if (job.state == storage::JobState::Succeeded)
    links["analysis"] = scanLink(job.scan_id) + "/analysis";
  if (job.state == storage::JobState::Failed || job.state == storage::JobState::Cancelled) {
    links["retry"] = jobLink(job.id) + "/retry";
  }
  return {{"id", job.id},
          {"scan_id", job.scan_id},
          {"state", storage::jobStateName(job.state)},
          // A queued job has not begun a stage: stored as "" until it is claimed.
          {"stage", job.stage.empty() ? std::string("queued") : job.stage},
          {"progress", job.progress},
          {"error", optionalJson(job.error)},
          {"attempts", job.attempts},
          {"cancel_requested", job.cancel_requested},
          {"created_at", job.created_at},
          {"started_at", optionalJson(job.started_at)},
          {"finished_at", optionalJson(job.finished_at)},
          {"updated_at", job.updated_at},
          {"links", links}};
}

json scanSummary(storage::Store& store, const storage::ScanRow& scan) {
  const auto job = store.latestJobOfScan(scan.id);
  json doc = {{"id", scan.id},
              {"tower", scan.tower},
              {"segment", scan.segment},
              {"order", scan.order ? json(*scan.order) : json(nullptr)},
              {"units", scan.units},
              {"format", scan.format},
              {"size_bytes", scan.size_bytes},
              {"sha256", scan.sha256},
              {"original_name", optionalJson(scan.original_name)},
              {"created_at", scan.created_at},
              {"state", job ? std::string(storage::jobStateName(job->state)) : "unknown"}};
  doc["job"] = job ? jobJson(*job) : json(nullptr);
  doc["links"] = {{"self", scanLink(scan.id)},
                  {"analysis", scanLink(scan.id) + "/analysis"},
                  {"upper_contour", scanLink(scan.id) + "/faces/upper/contour"},
                  {"lower_contour", scanLink(scan.id) + "/faces/lower/contour"},
                  {"assembly_checks", scanChecksLink(scan.id)}};
  if (job) doc["links"]["job"] = jobLink(job->id);
  return doc;
}
}  // namespace towerscan::api
