#include "api/TowerRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Middleware.h"
#include "api/Paging.h"
#include "api/RequestBodies.h"
#include "api/ScanJson.h"
#include "api/Text.h"
#include "service/Checks.h"
#include "service/Webhooks.h"

#include <nlohmann/json.hpp>

#include <cctype>

namespace towerscan::api {
namespace {

using nlohmann::json;

storage::TowerRow requireTower(ApiContext& ctx, const std::string& name) {
  auto tower = ctx.store.tower(name);
  if (!tower) fail(404, "tower \"" + name + "\" does not exist");
  return *tower;
}

std::string encodePathSegment(const std::string& text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '_' || c == '~') {
      out += c;
    } else {
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

std::string towerLink(const std::string& name) {
  return "/api/v1/towers/" + encodePathSegment(name);
}

json towerToleranceJson(const storage::TowerRow& tower, const ApiContext& ctx) {
  const storage::TowerErectionRow& own = tower.erection;
  const service::ErectionDefaults used =
      service::towerErectionSettings(tower, ctx.options.erection);
  const auto source = [](const std::optional<double>& v) { return v ? "tower" : "server"; };
  const auto& t = used.tolerances;
  return {
      {"tolerance_mm", tower.tolerance_mm.value_or(ctx.options.check_tolerance_mm)},
      {"tolerance_source", source(tower.tolerance_mm)},
      {"erection",
       {{"verticality_ratio", t.verticality_ratio},
        {"verticality_mm", t.verticality_mm ? json(*t.verticality_mm) : json(nullptr)},
        {"corner_step_mm", t.corner_step_mm},
        {"min_contact_ratio", t.min_contact_ratio},
        {"max_shim_mm", used.corrections.max_shim_mm},
        {"sources",
         {{"verticality", source(own.verticality_mm ? own.verticality_mm : own.verticality_ratio)},
          {"corner_step_mm", source(own.corner_step_mm)},
          {"min_contact_ratio", source(own.min_contact_ratio)},
          {"max_shim_mm", source(own.max_shim_mm)}}}}}};
}

json callbackJson(ApiContext& ctx, const std::string& tower) {
  const auto url = ctx.store.towerCallback(tower);
  return url ? json(*url) : json(nullptr);
}

/// The tower's erection fields with the request's in place (a field it leaves out stays).
storage::TowerErectionRow mergedErection(const std::optional<storage::TowerRow>& tower,
                                         const TowerRequest& request) {
  storage::TowerErectionRow row = tower ? tower->erection : storage::TowerErectionRow{};
  for (const auto& [name, value] : request.erection) {
    if (name == "verticality_ratio") row.verticality_ratio = value;
    if (name == "verticality_mm") row.verticality_mm = value;
    if (name == "corner_step_mm") row.corner_step_mm = value;
    if (name == "min_contact_ratio") row.min_contact_ratio = value;
    if (name == "max_shim_mm") row.max_shim_mm = value;
  }
  return row;
}

}  // namespace

void listTowers(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
                ApiContext& ctx) {
  const PageRequest page = pageRequest(req);
  std::vector<storage::TowerRow> rows = ctx.store.towers();
  json doc = pageOfList(req, "/api/v1/towers", page, rows);
  json towers = json::array();
  for (const auto& t : rows) {
    json tower = {{"name", t.name},
                  {"segments", t.segments},
                  {"created_at", t.created_at},
                  {"links",
                   {{"segments", towerLink(t.name) + "/segments"},
                    {"assembly_checks", towerLink(t.name) + "/assembly-checks"}}}};
    tower.update(towerToleranceJson(t, ctx));
    tower["callback_url"] = callbackJson(ctx, t.name);
    towers.push_back(std::move(tower));
  }
  doc["towers"] = std::move(towers);
  sendJson(res, 200, doc);
}

void putTower(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& reader, ApiContext& ctx) {
  const std::string name = towerParam(req);
  if (const std::string problem = nameProblem("tower", name); !problem.empty()) fail(400, problem);
  const TowerRequest request = parseTowerRequest(readJsonBody(req, reader, ctx));
  if (request.callback_url) {
    const std::string problem =
        service::callbackProblem(*request.callback_url, ctx.options.webhook_allow);
    if (!problem.empty()) fail(422, problem, "callback-not-allowed");
  }
  storage::TowerRow tower = request.sets_tolerance
                                ? ctx.store.setTowerTolerance(name, request.tolerance_mm)
                                : ctx.store.tower(name).value_or(storage::TowerRow{});
  if (!request.erection.empty()) {
    tower = ctx.store.setTowerErection(name, mergedErection(ctx.store.tower(name), request));
  }
  if (request.sets_callback) {
    ctx.store.setTowerCallback(name, request.callback_url);
    tower = *ctx.store.tower(name);
  }
  // New tolerances may change the erection's verdict (an event when the tower has a callback).
  if (request.sets_tolerance || !request.erection.empty()) {
    (void)service::noteTowerVerdict(ctx.store, name, ctx.options.erection);
  }
  json doc = {{"name", tower.name}, {"segments", tower.segments}, {"created_at", tower.created_at}};
  doc.update(towerToleranceJson(tower, ctx));
  doc["callback_url"] = callbackJson(ctx, name);
  sendJson(res, 200, doc);
}

void listSegments(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader&, ApiContext& ctx) {
  const storage::TowerRow tower = requireTower(ctx, towerParam(req));
  const PageRequest page = pageRequest(req);
  std::vector<storage::SegmentRow> rows = ctx.store.segments(tower.id);
  json doc = pageOfList(req, towerLink(tower.name) + "/segments", page, rows);
  json segments = json::array();
  for (const auto& segment : rows) {
    json scans = json::array();
    for (const auto& scan : ctx.store.scansOfSegment(segment.id)) {
      scans.push_back(scanSummary(ctx.store, scan));
    }
    segments.push_back({{"name", segment.name},
                        {"order", segment.order ? json(*segment.order) : json(nullptr)},
                        {"created_at", segment.created_at},
                        {"scans", scans}});
  }
  doc["tower"] = tower.name;
  doc["segments"] = std::move(segments);
  sendJson(res, 200, doc);
}

void listTowerChecks(const httplib::Request& req, httplib::Response& res,
                     const httplib::ContentReader&, ApiContext& ctx) {
  const storage::TowerRow tower = requireTower(ctx, towerParam(req));
  const PageRequest page = pageRequest(req);
  storage::CheckFilter filter;
  filter.tower = tower.name;
  std::vector<storage::CheckRow> rows = ctx.store.checksPage(filter, page.after, page.limit + 1);
  json doc = finishPage(req, towerLink(tower.name) + "/assembly-checks", page, rows);
  json checks = json::array();
  for (const auto& check : rows) checks.push_back(checkSummary(ctx.store, check));
  doc["tower"] = tower.name;
  doc["assembly_checks"] = std::move(checks);
  sendJson(res, 200, doc);
}

}  // namespace towerscan::api
