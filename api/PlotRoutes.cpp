#include "api/PlotRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Plot.h"
#include "service/StoredAnalysis.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace towerscan::api {
namespace {

using nlohmann::json;
using storage::Id;

// One face of a stored analysis; nullopt when the scan has none stored.
std::optional<engine::FaceAnalysis> storedFace(storage::Store& store, Id scan_id,
                                               std::string_view side) {
  const auto analysis = service::loadStoredAnalysis(store, scan_id);
  if (!analysis) return std::nullopt;
  return analysis->face(side);
}

std::string waitingDetail(const storage::CheckRow& check, const json& doc) {
  std::string detail = "assembly check " + std::to_string(check.id);
  if (check.state == storage::CheckState::Failed)
    return detail + " failed: " + check.error.value_or("?");
  detail += " is " + std::string(storage::checkStateName(check.state));
  std::string scans;
  for (const json& id : doc.value("waiting_for_scans", json::array()))
    scans += (scans.empty() ? "" : ", ") + id.dump();
  if (!scans.empty()) detail += ", waiting for the analysis of scan " + scans;
  return detail + "; it has no picture yet";
}

}  // namespace

std::optional<CheckPicture> finishedCheckPicture(const httplib::Request& req,
                                                 httplib::Response& res, storage::Store& store) {
  const Id id = idParam(req);
  const auto check = store.check(id);
  if (!check) fail(404, "assembly check " + std::to_string(id) + " does not exist");
  json doc = checkJson(store, *check);
  if (check->state != storage::CheckState::Succeeded || !check->report_json) {
    Problem problem = makeProblem(409, waitingDetail(*check, doc), "check-not-ready");
    problem.instance = checkLink(id);
    sendProblem(res, problem);
    return std::nullopt;
  }
  const auto upper = storedFace(store, check->upper_scan, "upper");
  const auto lower = storedFace(store, check->lower_scan, "lower");
  std::string svg = checkPlotSvg(doc, upper ? &*upper : nullptr, lower ? &*lower : nullptr);
  return CheckPicture{*check, std::move(doc), std::move(svg)};
}

void checkPlot(const httplib::Request& req, httplib::Response& res, storage::Store& store) {
  const auto picture = finishedCheckPicture(req, res, store);
  if (!picture) return;
  sendCached(req, res, picture->svg, kSvgContentType);
}

void facePlot(const httplib::Request& req, httplib::Response& res, storage::Store& store) {
  const Id id = idParam(req);
  const std::string side = req.matches[2];
  const storage::ScanRow scan = requireScan(store, id);
  const service::StoredAnalysis analysis = requireAnalysis(store, id);
  if (!analysis.face(side)) {
    fail(404, "scan " + std::to_string(id) + " has no " + side + " end face");
  }
  const std::vector<float> sample = store.faceSample(id, side).value_or(std::vector<float>{});
  const FacePlotCaption caption{
      "tower " + scan.tower + ", segment " + scan.segment + ", scan " + std::to_string(id),
      scan.created_at};
  sendCached(req, res, facePlotSvg(*analysis.face(side), sample, caption), kSvgContentType);
}

}  // namespace towerscan::api
