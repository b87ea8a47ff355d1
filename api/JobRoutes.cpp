#include "api/JobRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Paging.h"
#include "api/ScanJson.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

using nlohmann::json;
using storage::Id;

void listJobs(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
              ApiContext& ctx) {
  std::optional<storage::JobState> state;
  if (const auto text = param(req, "state")) {
    state = storage::parseJobState(*text);
    if (!state) fail(400, "state must be queued, running, succeeded, failed or cancelled");
  }
  std::optional<Id> scan_id;
  if (req.has_param("scan_id")) scan_id = intParam(req, "scan_id", 0, 1, kMaxId);
  const PageRequest page = pageRequest(req);
  std::vector<storage::JobRow> rows =
      ctx.store.jobsPage(state, scan_id, page.after, page.limit + 1);
  json doc = finishPage(req, "/api/v1/jobs", page, rows);
  json jobs = json::array();
  for (const auto& job : rows) jobs.push_back(jobJson(job));
  doc["jobs"] = std::move(jobs);
  doc["total"] = ctx.store.countJobs(state, scan_id);
  sendJson(res, 200, doc);
}

void getJob(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
            ApiContext& ctx) {
  const Id id = idParam(req);
  const auto job = ctx.store.job(id);
  if (!job) fail(404, "job " + std::to_string(id) + " does not exist");
  sendJson(res, 200, jobJson(*job));
}

void cancelJob(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
               ApiContext& ctx) {
  const Id id = idParam(req);
  switch (ctx.store.requestCancel(id)) {
    case storage::JobChange::NotFound:
      fail(404, "job " + std::to_string(id) + " does not exist");
    case storage::JobChange::WrongState: {
      const auto job = ctx.store.job(id);
      fail(409,
           "job " + std::to_string(id) + " is already " +
               std::string(storage::jobStateName(job->state)),
           "wrong-job-state");
    }
    case storage::JobChange::Done:
      break;
  }
  const auto job = ctx.store.job(id);
  if (job->state == storage::JobState::Cancelled) {
    // Checks waiting for this scan's analysis fail with the reason instead of waiting.
    for (const auto& check : ctx.store.unfinishedChecks(job->scan_id)) {
      (void)service::runCheck(ctx.store, check, ctx.options.analysis, ctx.options.execution);
    }
  }
  // A running job stops at its next stage boundary: accepted, not done.
  sendJson(res, job->state == storage::JobState::Cancelled ? 200 : 202, jobJson(*job));
}

void retryJob(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& reader, ApiContext& ctx) {
  reader([](const char*, std::size_t) { return true; });  // any body is ignored
  const Id id = idParam(req);
  switch (ctx.store.retryJob(id)) {
    case storage::JobChange::NotFound:
      fail(404, "job " + std::to_string(id) + " does not exist");
    case storage::JobChange::WrongState: {
      const auto job = ctx.store.job(id);
      fail(409,
           "job " + std::to_string(id) + " is " + std::string(storage::jobStateName(job->state)) +
               "; only failed or cancelled jobs can be retried",
           "wrong-job-state");
    }
    case storage::JobChange::Done:
      break;
  }
  if (ctx.wake_workers) ctx.wake_workers();
  res.set_header("Location", jobLink(id));
  sendJson(res, 202, jobJson(*ctx.store.job(id)));
}

}  // namespace towerscan::api
