#include "api/CheckRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Middleware.h"
#include "api/Paging.h"
#include "api/Problem.h"
#include "api/RequestBodies.h"
#include "api/RequestChecks.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {
namespace {

using storage::Id;

}  // namespace

void createCheck(const httplib::Request& req, httplib::Response& res,
                 const httplib::ContentReader& reader, ApiContext& ctx) {
  const CheckRequest request = parseCheckRequest(readJsonBody(req, reader, ctx));
  const Id upper = request.upper_scan;
  const Id lower = request.lower_scan;
  std::vector<storage::ScanRow> scans;
  for (const Id id : {upper, lower}) {
    const auto scan = ctx.store.scan(id);
    if (!scan) fail(422, "scan " + std::to_string(id) + " does not exist");
    scans.push_back(*scan);
  }
  if (scans[0].tower != scans[1].tower) {
    fail(422, "scan " + std::to_string(upper) + " is of tower \"" + scans[0].tower +
                  "\" and scan " + std::to_string(lower) + " of tower \"" + scans[1].tower +
                  "\": a check pairs two segments of one tower");
  }
  const double tolerance = request.tolerance_mm.value_or(
      service::towerTolerance(ctx.store, scans[0].tower, ctx.options.check_tolerance_mm));
  if (scans[0].segment_id == scans[1].segment_id) {
    fail(422, "scans " + std::to_string(upper) + " and " + std::to_string(lower) +
                  " are both of segment \"" + scans[0].segment +
                  "\": a check pairs two different segments");
  }
  const Id id = ctx.store.createCheck(upper, lower, tolerance, false,
                                      {request.mode, request.rule, request.contact_gap_mm});
  const storage::CheckRow check = service::runCheck(ctx.store, *ctx.store.check(id),
                                                    ctx.options.analysis, ctx.options.execution);
  res.set_header("Location", checkLink(id));
  if (check.state == storage::CheckState::Failed) {
    Problem problem = makeProblem(422, check.error.value_or("the check failed"), "check-failed");
    problem.instance = checkLink(id);
    sendProblem(res, problem);
    return;
  }
  if (check.state == storage::CheckState::Succeeded) {
    sendJson(res, 201, checkJson(ctx.store, check));
    return;
  }
  sendJson(res, 202,
           {{"id", id},
            {"state", storage::checkStateName(check.state)},
            {"links", {{"self", checkLink(id)}}}});
}

void getCheck(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
              ApiContext& ctx) {
  const Id id = idParam(req);
  const auto check = ctx.store.check(id);
  if (!check) fail(404, "assembly check " + std::to_string(id) + " does not exist");
  sendCached(req, res, dumpJson(checkJson(ctx.store, *check)), "application/json");
}

void listChecks(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
                ApiContext& ctx) {
  storage::CheckFilter filter;
  filter.tower = param(req, "tower");
  filter.segment = param(req, "segment");
  if (req.has_param("scan_id")) filter.scan_id = intParam(req, "scan_id", 0, 1, kMaxId);
  if (const auto text = param(req, "state")) {
    filter.state = storage::parseCheckState(*text);
    if (!filter.state) fail(400, "state must be pending, succeeded or failed");
  }
  filter.current = boolParam(req, "current");
  filter.within_tolerance = boolParam(req, "within_tolerance");
  const PageRequest page = pageRequest(req);
  std::vector<storage::CheckRow> rows = ctx.store.checksPage(filter, page.after, page.limit + 1);
  nlohmann::json doc = finishPage(req, "/api/v1/assembly-checks", page, rows);
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& check : rows) checks.push_back(checkSummary(ctx.store, check));
  doc["assembly_checks"] = std::move(checks);
  sendJson(res, 200, doc);
}

}  // namespace towerscan::api
