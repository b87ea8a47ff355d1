#include "api/Routes.h"

#include <array>

namespace towerscan::api {
namespace {

constexpr std::string_view kUploadQuery =
    "tower,segment,units,order,format,register,design_x,callback_url";

constexpr std::array kRoutes = {
    Route{Method::Get, "/healthz"},
    Route{Method::Get, "/readyz"},
    Route{Method::Get, "/"},  // the dashboard (api/Dashboard.h) and its assets
    Route{Method::Get, "/app.js"},
    Route{Method::Get, "/erection.js"},
    Route{Method::Get, "/style.css"},
    Route{Method::Get, "/favicon.svg"},
    Route{Method::Get, "/metrics"},
    Route{Method::Get, "/api/v1/version"},
    Route{Method::Get, "/api/v1/scans", "tower,segment,state,current,limit,cursor"},
    Route{Method::Post, "/api/v1/scans", kUploadQuery},
    Route{Method::Put, "/api/v1/scans", kUploadQuery},
    // Resumable uploads, tus 1.0 (api/TusRoutes.h); GET serves HEAD.
    Route{Method::Options, "/api/v1/uploads"},
    Route{Method::Post, "/api/v1/uploads"},
    Route{Method::Get, "/api/v1/uploads/{id}"},
    Route{Method::Patch, "/api/v1/uploads/{id}"},
    Route{Method::Delete, "/api/v1/uploads/{id}"},
    Route{Method::Get, "/api/v1/scans/{id}"},
    Route{Method::Delete, "/api/v1/scans/{id}"},
    Route{Method::Get, "/api/v1/scans/{id}/analysis"},
    Route{Method::Get, "/api/v1/scans/{id}/faces/{face}/contour"},
    Route{Method::Get, "/api/v1/scans/{id}/faces/{face}/plot.svg"},
    Route{Method::Get, "/api/v1/jobs", "state,scan_id,limit,cursor"},
    Route{Method::Get, "/api/v1/jobs/{id}"},
    Route{Method::Delete, "/api/v1/jobs/{id}"},
    Route{Method::Post, "/api/v1/jobs/{id}/retry"},
    Route{Method::Get, "/api/v1/towers", "limit,cursor"},
    Route{Method::Put, "/api/v1/towers/{tower}"},
    Route{Method::Get, "/api/v1/towers/{tower}/segments", "limit,cursor"},
    Route{Method::Get, "/api/v1/towers/{tower}/assembly-checks", "limit,cursor"},
    Route{Method::Get, "/api/v1/assembly-checks",
          "tower,segment,scan_id,state,current,within_tolerance,limit,cursor"},
    Route{Method::Get, "/api/v1/towers/{tower}/erection"},
    Route{Method::Get, "/api/v1/towers/{tower}/erection.svg"},
    Route{Method::Get, "/api/v1/towers/{tower}/erection/report.pdf", "project"},
    Route{Method::Post, "/api/v1/assembly-checks"},
    Route{Method::Get, "/api/v1/assembly-checks/{id}"},
    Route{Method::Get, "/api/v1/assembly-checks/{id}/plot.svg"},
    Route{Method::Get, "/api/v1/assembly-checks/{id}/report.pdf", "project"},
    Route{Method::Get, "/api/v1/webhook-deliveries", "state,limit,cursor"},
};

}  // namespace

std::string_view methodName(Method method) {
  switch (method) {
    case Method::Get:
      return "GET";
    case Method::Post:
      return "POST";
    case Method::Put:
      return "PUT";
    case Method::Patch:
      return "PATCH";
    case Method::Delete:
      return "DELETE";
    case Method::Options:
      return "OPTIONS";
  }
  return "?";
}

std::span<const Route> routes() {
  return kRoutes;
}

std::vector<std::string_view> queryNames(const Route& route) {
  std::vector<std::string_view> names;
  std::string_view rest = route.query;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    names.push_back(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
  }
  return names;
}

std::string routePattern(std::string_view path) {
  std::string pattern;
  for (std::size_t i = 0; i < path.size();) {
    if (path[i] != '{') {
      pattern += path[i] == '.' ? std::string("\\.") : std::string(1, path[i]);
      ++i;
      continue;
    }
    const std::size_t close = path.find('}', i);
    const std::string_view name = path.substr(i + 1, close - i - 1);
    if (name == "face") {
      pattern += "(upper|lower)";
    } else if (name == "tower") {
      pattern += "(.+)";
    } else {
      pattern += "([^/]+)";
    }
    i = close + 1;
  }
  return pattern;
}

}  // namespace towerscan::api
