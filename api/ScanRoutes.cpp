#include "api/ScanRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Paging.h"
#include "api/ScanJson.h"
#include "service/ReportJson.h"
#include "service/StoredAnalysis.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

using nlohmann::json;
using storage::Id;

void getScan(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
             ApiContext& ctx) {
  storage::Store& store = ctx.store;
  const storage::ScanRow scan = requireScan(store, idParam(req));
  json doc = scanSummary(store, scan);
  doc["analysed"] = store.analysis(scan.id).has_value();
  sendJson(res, 200, doc);
}

void listScans(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
               ApiContext& ctx) {
  storage::ScanFilter filter;
  filter.tower = param(req, "tower");
  filter.segment = param(req, "segment");
  if (const auto text = param(req, "state")) {
    filter.state = storage::parseJobState(*text);
    if (!filter.state) fail(400, "state must be queued, running, succeeded, failed or cancelled");
  }
  filter.current = boolParam(req, "current");
  const PageRequest page = pageRequest(req);
  std::vector<storage::ScanRow> rows = ctx.store.scansPage(filter, page.after, page.limit + 1);
  json doc = finishPage(req, "/api/v1/scans", page, rows);
  json scans = json::array();
  for (const auto& scan : rows) {
    json summary = scanSummary(ctx.store, scan);
    // A scan's analysis is stored as its job succeeds, a terminal state: no need to read it.
    summary["analysed"] = summary["state"] == "succeeded";
    scans.push_back(std::move(summary));
  }
  doc["scans"] = std::move(scans);
  sendJson(res, 200, doc);
}

void deleteScan(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
                ApiContext& ctx) {
  const storage::Id id = idParam(req);
  const storage::ScanDeletion deletion = ctx.store.deleteScan(id);
  switch (deletion.outcome) {
    case storage::ScanDeletion::Outcome::NotFound:
      fail(404, "scan " + std::to_string(id) + " does not exist");
    case storage::ScanDeletion::Outcome::JobRunning:
      fail(409,
           "scan " + std::to_string(id) + " has job " + std::to_string(deletion.running_job) +
               " running: cancel it first (DELETE " + jobLink(deletion.running_job) +
               "), then delete the scan",
           "job-running");
    case storage::ScanDeletion::Outcome::Done:
      break;
  }
  std::int64_t removed = 0;
  for (const std::string& file : deletion.files) {
    try {
      if (ctx.data.remove(file)) ++removed;
    } catch (const storage::FileError& e) {
      if (ctx.log_error)
        ctx.log_error("scan " + std::to_string(id) + ": cannot remove a file: " + e.what());
    }
  }
  sendJson(res, 200,
           {{"deleted_scan", id},
            {"jobs", deletion.jobs},
            {"assembly_checks", deletion.checks},
            {"files", removed}});
}

void getAnalysis(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
                 ApiContext& ctx) {
  const Id id = idParam(req);
  json doc = requireAnalysis(ctx.store, id).document;
  doc["scan_id"] = id;
  sendCached(req, res, dumpJson(doc), "application/json");
}

void getContour(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
                ApiContext& ctx) {
  const Id id = idParam(req);
  const std::string side = req.matches[2];
  const service::StoredAnalysis analysis = requireAnalysis(ctx.store, id);
  const auto& face = analysis.face(side);
  if (!face) fail(404, "scan " + std::to_string(id) + " has no " + side + " end face");
  json doc = service::contourJson(*face);
  doc["scan_id"] = id;
  sendJson(res, 200, doc);
}

}  // namespace towerscan::api
