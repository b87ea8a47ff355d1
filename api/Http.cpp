#include "api/Http.h"

#include "api/CheckRoutes.h"
#include "api/Dashboard.h"
#include "api/ErectionRoutes.h"
#include "api/HttpSupport.h"
#include "api/JobRoutes.h"
#include "api/MetricsHandler.h"
#include "api/Middleware.h"
#include "api/PlotRoutes.h"
#include "api/Routes.h"
#include "api/ScanRoutes.h"
#include "api/TowerRoutes.h"
#include "api/TusRoutes.h"
#include "api/UploadReceiver.h"
#include "api/WebhookRoutes.h"
#include "api/pdf/ReportRoutes.h"

#include <map>
#include <stdexcept>
#include <utility>

namespace towerscan::api {
namespace {

void healthz(const httplib::Request&, httplib::Response& res, const httplib::ContentReader&,
             ApiContext&) {
  sendJson(res, 200, {{"status", "ok"}});
}

void version(const httplib::Request&, httplib::Response& res, const httplib::ContentReader&,
             ApiContext&) {
  sendJson(res, 200, {{"version", TOWERSCAN_VERSION}, {"api", "v1"}});
}

void readyz(const httplib::Request&, httplib::Response& res, const httplib::ContentReader&,
            ApiContext& ctx) {
  if (!ctx.store.ping()) fail(503, "the database does not answer");
  const auto free_bytes = ctx.data.freeBytes();
  if (free_bytes < ctx.options.min_free_bytes) {
    fail(503, "only " + std::to_string(free_bytes) + " bytes free on the data disk");
  }
  sendJson(res, 200, {{"status", "ready"}, {"free_bytes", free_bytes}});
}

// The dashboard needs no context (so its test calls serveDashboard alone).
void dashboard(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
               ApiContext&) {
  serveDashboard(req, res);
}

void checkPlotRoute(const httplib::Request& req, httplib::Response& res,
                    const httplib::ContentReader&, ApiContext& ctx) {
  checkPlot(req, res, ctx.store);
}

void checkReportRoute(const httplib::Request& req, httplib::Response& res,
                      const httplib::ContentReader&, ApiContext& ctx) {
  checkReport(req, res, ctx.store);
}

void facePlotRoute(const httplib::Request& req, httplib::Response& res,
                   const httplib::ContentReader&, ApiContext& ctx) {
  facePlot(req, res, ctx.store);
}

using HandlerTable = std::map<std::pair<Method, std::string_view>, Handler>;

HandlerTable handlers() {
  return {
      {{Method::Get, "/healthz"}, healthz},
      {{Method::Get, "/readyz"}, readyz},
      {{Method::Get, "/"}, dashboard},
      {{Method::Get, "/app.js"}, dashboard},
      {{Method::Get, "/erection.js"}, dashboard},
      {{Method::Get, "/style.css"}, dashboard},
      {{Method::Get, "/favicon.svg"}, dashboard},
      {{Method::Get, "/metrics"}, serveMetrics},
      {{Method::Get, "/api/v1/version"}, version},
      {{Method::Get, "/api/v1/scans"}, listScans},
      {{Method::Post, "/api/v1/scans"}, receiveUpload},
      {{Method::Put, "/api/v1/scans"}, receiveUpload},
      {{Method::Options, "/api/v1/uploads"}, tusOptions},
      {{Method::Post, "/api/v1/uploads"}, tusCreate},
      {{Method::Get, "/api/v1/uploads/{id}"}, tusStatus},
      {{Method::Patch, "/api/v1/uploads/{id}"}, tusPatch},
      {{Method::Delete, "/api/v1/uploads/{id}"}, tusTerminate},
      {{Method::Get, "/api/v1/scans/{id}"}, getScan},
      {{Method::Delete, "/api/v1/scans/{id}"}, deleteScan},
      {{Method::Get, "/api/v1/scans/{id}/analysis"}, getAnalysis},
      {{Method::Get, "/api/v1/scans/{id}/faces/{face}/contour"}, getContour},
      {{Method::Get, "/api/v1/scans/{id}/faces/{face}/plot.svg"}, facePlotRoute},
      {{Method::Get, "/api/v1/jobs"}, listJobs},
      {{Method::Get, "/api/v1/jobs/{id}"}, getJob},
      {{Method::Delete, "/api/v1/jobs/{id}"}, cancelJob},
      {{Method::Post, "/api/v1/jobs/{id}/retry"}, retryJob},
      {{Method::Get, "/api/v1/towers"}, listTowers},
      {{Method::Put, "/api/v1/towers/{tower}"}, putTower},
      {{Method::Get, "/api/v1/towers/{tower}/segments"}, listSegments},
      {{Method::Get, "/api/v1/towers/{tower}/assembly-checks"}, listTowerChecks},
      {{Method::Get, "/api/v1/assembly-checks"}, listChecks},
      {{Method::Get, "/api/v1/towers/{tower}/erection"}, getErection},
      {{Method::Get, "/api/v1/towers/{tower}/erection.svg"}, getErectionSvg},
      {{Method::Get, "/api/v1/towers/{tower}/erection/report.pdf"}, getErectionReport},
      {{Method::Post, "/api/v1/assembly-checks"}, createCheck},
      {{Method::Get, "/api/v1/assembly-checks/{id}"}, getCheck},
      {{Method::Get, "/api/v1/assembly-checks/{id}/plot.svg"}, checkPlotRoute},
      {{Method::Get, "/api/v1/assembly-checks/{id}/report.pdf"}, checkReportRoute},
      {{Method::Get, "/api/v1/webhook-deliveries"}, listWebhookDeliveries},
  };
}

}  // namespace

void mountApi(httplib::Server& server, ApiContext& ctx) {
  HandlerTable table = handlers();
  const Handler retry = table.at({Method::Post, "/api/v1/jobs/{id}/retry"});
  for (const Route& route : routes()) {
    const auto it = table.find({route.method, route.path});
    if (it == table.end() || it->second == nullptr) {
      throw std::logic_error("no handler for " + std::string(methodName(route.method)) + " " +
                             std::string(route.path));
    }
    const std::string pattern = routePattern(route.path);
    switch (route.method) {
      case Method::Get:
        server.Get(pattern, withoutBody(it->second, route, ctx));
        break;
      case Method::Delete:
        server.Delete(pattern, withoutBody(it->second, route, ctx));
        break;
      case Method::Post:
        server.Post(pattern, withBody(it->second, route, ctx));
        break;
      case Method::Put:
        server.Put(pattern, withBody(it->second, route, ctx));
        break;
      case Method::Patch:
        server.Patch(pattern, withBody(it->second, route, ctx));
        break;
      case Method::Options:
        server.Options(pattern, withoutBody(it->second, route, ctx));
        break;
    }
    table.erase(it);
  }
  if (!table.empty()) throw std::logic_error("a handler has no route in routes()");
  installMiddleware(server, ctx, retry);
}

}  // namespace towerscan::api
