#include "api/Dashboard.h"

#include "api/HttpSupport.h"
#include "storage/Sha256.h"

#include <map>
#include <string>

namespace towerscan::api {
namespace {

// Quoted digests, computed once: the assets cannot change while the binary runs.
const std::map<std::string_view, std::string>& etags() {
  static const std::map<std::string_view, std::string> table = [] {
    std::map<std::string_view, std::string> out;
    for (const WebAsset& asset : webAssets()) {
      storage::Sha256 hash;
      hash.update(asset.bytes);
      std::string tag(1, '"');
      tag.append(hash.hexDigest(), 0, 32).push_back('"');
      out[asset.name] = tag;
    }
    return out;
  }();
  return table;
}

bool endsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

}  // namespace

const WebAsset* dashboardAsset(std::string_view path) {
  if (path.empty() || path.front() != '/') return nullptr;
  const std::string_view name = path == "/" ? "index.html" : path.substr(1);
  if (path != "/" && name == "index.html") return nullptr;  // one address for the page
  for (const WebAsset& asset : webAssets()) {
    if (asset.name == name) return &asset;
  }
  return nullptr;
}

std::string_view webContentType(std::string_view name) {
  if (endsWith(name, ".html")) return "text/html; charset=utf-8";
  if (endsWith(name, ".js")) return "text/javascript; charset=utf-8";
  if (endsWith(name, ".css")) return "text/css; charset=utf-8";
  if (endsWith(name, ".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

void serveDashboard(const httplib::Request& req, httplib::Response& res) {
  const WebAsset* asset = dashboardAsset(req.path);
  if (!asset) fail(404, "no such resource: " + req.path);
  const std::string& etag = etags().at(asset->name);
  res.set_header("ETag", etag);
  // Revalidated at every load, so a new binary's page shows at once; the ETag keeps it cheap.
  res.set_header("Cache-Control", "no-cache");
  res.set_header("Content-Security-Policy", std::string(kDashboardCsp));
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  if (req.get_header_value("If-None-Match") == etag) {
    res.status = 304;
    return;
  }
  res.status = 200;
  res.set_content(std::string(asset->bytes), std::string(webContentType(asset->name)));
}

}  // namespace towerscan::api
