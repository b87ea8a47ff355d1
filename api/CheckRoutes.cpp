#include "api/CheckRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Middleware.h"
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
    Problem problem = makeProblem(422, check.error.value_or("the check failed"));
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
  sendJson(res, 200, checkJson(ctx.store, *check));
}

}  // namespace towerscan::api
