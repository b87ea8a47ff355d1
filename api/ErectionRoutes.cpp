#include "api/ErectionRoutes.h"

#include "api/ErectionJson.h"
#include "api/ErectionPlot.h"
#include "api/HttpSupport.h"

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

}  // namespace towerscan::api
