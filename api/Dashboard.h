#pragma once
/// The dashboard: the static page in api/web/ (no framework, no build step), embedded into
/// the binary at build time by api/web/embed.cmake and served at "/" with its assets. The
/// page and its assets are public: they hold no data, and the page asks for the token.

#include <httplib.h>

#include <span>
#include <string_view>

namespace towerscan::api {

/// One embedded file of api/web/.
struct WebAsset {
  std::string_view name;   ///< file name in api/web/, e.g. "app.js"
  std::string_view bytes;  ///< its contents
};

/// Every embedded file, in the order api/CMakeLists.txt lists them (generated source).
[[nodiscard]] std::span<const WebAsset> webAssets();

/// The asset a request path serves: "/" is index.html, "/NAME" is NAME; null otherwise.
[[nodiscard]] const WebAsset* dashboardAsset(std::string_view path);

/// "text/html; charset=utf-8", "text/javascript; charset=utf-8", … by the name's extension.
[[nodiscard]] std::string_view webContentType(std::string_view name);

/// The Content-Security-Policy sent with every asset: scripts and styles from this origin
/// only (no inline script), pictures also from blob: URLs, requests to this origin only.
inline constexpr std::string_view kDashboardCsp =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "
    "connect-src 'self'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// GET handler of "/" and every asset path: the bytes with their content type, an ETag
/// (304 when If-None-Match has it), Cache-Control: no-cache and kDashboardCsp.
void serveDashboard(const httplib::Request& req, httplib::Response& res);

}  // namespace towerscan::api
