#include "api/TowerRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/ScanJson.h"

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

}  // namespace

void listTowers(const httplib::Request&, httplib::Response& res, const httplib::ContentReader&,
                ApiContext& ctx) {
  json towers = json::array();
  for (const auto& t : ctx.store.towers()) {
    towers.push_back({{"name", t.name},
                      {"segments", t.segments},
                      {"created_at", t.created_at},
                      {"links",
                       {{"segments", towerLink(t.name) + "/segments"},
                        {"assembly_checks", towerLink(t.name) + "/assembly-checks"}}}});
  }
  sendJson(res, 200, {{"towers", towers}});
}

void listSegments(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader&, ApiContext& ctx) {
  const storage::TowerRow tower = requireTower(ctx, towerParam(req));
  json segments = json::array();
  for (const auto& segment : ctx.store.segments(tower.id)) {
    json scans = json::array();
    for (const auto& scan : ctx.store.scansOfSegment(segment.id)) {
      scans.push_back(scanSummary(ctx.store, scan));
    }
    segments.push_back({{"name", segment.name},
                        {"order", segment.order ? json(*segment.order) : json(nullptr)},
                        {"created_at", segment.created_at},
                        {"scans", scans}});
  }
  sendJson(res, 200, {{"tower", tower.name}, {"segments", segments}});
}

void listTowerChecks(const httplib::Request& req, httplib::Response& res,
                     const httplib::ContentReader&, ApiContext& ctx) {
  const storage::TowerRow tower = requireTower(ctx, towerParam(req));
  json checks = json::array();
  for (const auto& check : ctx.store.checksOfTower(tower.id)) {
    json summary = {{"id", check.id},
                    {"state", storage::checkStateName(check.state)},
                    {"upper_scan", check.upper_scan},
                    {"lower_scan", check.lower_scan},
                    {"tolerance_mm", check.tolerance_mm},
                    {"automatic", check.automatic},
                    {"kind", check.automatic ? "automatic" : "manual"},
                    {"current", check.current},
                    {"segments", checkSegments(ctx.store, check)},
                    {"created_at", check.created_at},
                    {"links", {{"self", checkLink(check.id)}}}};
    if (check.report_json) {
      const json report = json::parse(*check.report_json);
      summary["max_error_mm"] = report.value("max_error_mm", 0.0);
      summary["within_tolerance"] = report.value("within_tolerance", false);
    }
    if (check.error) summary["error"] = *check.error;
    checks.push_back(summary);
  }
  sendJson(res, 200, {{"tower", tower.name}, {"assembly_checks", checks}});
}

}  // namespace towerscan::api
