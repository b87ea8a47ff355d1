#include "api/ErectionRoutes.h"

#include "api/ErectionJson.h"
#include "api/ErectionPlot.h"
#include "api/HttpSupport.h"
#include "api/Text.h"
#include "api/pdf/ReportRoutes.h"
#include "service/ReportJson.h"

#include "engine/core/Error.h"

namespace towerscan::api {
namespace {

service::TowerErection erect(const httplib::Request& req, ApiContext& ctx) {
  const std::string tower = towerParam(req);
  try {
    return service::erectStoredTower(ctx.store, tower, ctx.options.erection);
  } catch (const engine::Error& e) {
    fail(e.kind() == engine::ErrorKind::NotFound ? 404 : 409, e.what());
  }
}

}  // namespace

nlohmann::json storedErectionJson(const service::TowerErection& t) {
  nlohmann::json doc =
      erectionJson(t.tower, t.segments, t.erection, t.corrections, t.settings.corrections);
  for (std::size_t i = 0; i < t.segments.size(); ++i) {
    auto& s = doc["segments"][i];
    s["scan"] = t.scans[i] != 0 ? nlohmann::json(t.scans[i]) : nlohmann::json(nullptr);
    s["sha256"] = t.scans[i] != 0 ? nlohmann::json(t.sha256[i]) : nlohmann::json(nullptr);
  }
  for (const auto& w : t.warnings) doc["warnings"].push_back(w);
  return doc;
}

void getErection(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
                 ApiContext& ctx) {
  sendJson(res, 200, storedErectionJson(erect(req, ctx)));
}

void getErectionSvg(const httplib::Request& req, httplib::Response& res,
                    const httplib::ContentReader&, ApiContext& ctx) {
  const service::TowerErection t = erect(req, ctx);
  res.status = 200;
  res.set_content(erectionSvg(t.tower, t.segments, t.erection), "image/svg+xml");
}

void getErectionReport(const httplib::Request& req, httplib::Response& res,
                       const httplib::ContentReader&, ApiContext& ctx) {
  ReportTitle title;
  if (const auto project = param(req, "project")) {
    const std::string problem = nameProblem("project", project);
    if (!problem.empty()) fail(400, problem);
    title.project = *project;
  }
  const service::TowerErection t = erect(req, ctx);
  title.tower = t.tower;
  title.date = utcNow();
  // The seating runs with the server's parameters, whatever each stored analysis used.
  title.method = service::methodJson(ctx.options.analysis, ctx.options.execution);
  for (std::size_t i = 0; i < t.segments.size(); ++i) {
    if (t.scans[i] == 0) continue;
    for (ReportFile& f : scanFiles(ctx.store, t.scans[i], "segment " + t.segments[i].name))
      title.files.push_back(std::move(f));
  }
  const std::string pdf =
      erectionReportPdf(storedErectionJson(t), title, erectionSvg(t.tower, t.segments, t.erection));
  res.status = 200;
  res.set_header("Content-Disposition", "inline; filename=\"erection-" + t.tower + ".pdf\"");
  res.set_content(pdf, kPdfContentType);
}

}  // namespace towerscan::api
