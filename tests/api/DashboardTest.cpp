#include "api/Dashboard.h"

#include "api/Problem.h"
#include "api/Routes.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <string>

namespace towerscan::api {
namespace {

std::string servedPath(std::string_view name) {
  return name == "index.html" ? "/" : "/" + std::string(name);
}

std::set<std::string> getRoutes() {
  std::set<std::string> out;
  for (const Route& r : routes()) {
    if (r.method == Method::Get) out.emplace(r.path);
  }
  return out;
}

TEST(DashboardTest, EmbedsEveryWebFileByteForByte) {
  ASSERT_FALSE(webAssets().empty());
  for (const WebAsset& asset : webAssets()) {
    EXPECT_EQ(asset.bytes,
              testing::readFile(testing::sourceDir() / "api" / "web" / std::string(asset.name)))
        << asset.name;
  }
}

TEST(DashboardTest, EveryAssetHasAGetRouteAndIsPublicByPath) {
  const auto get = getRoutes();
  for (const WebAsset& asset : webAssets()) {
    const std::string path = servedPath(asset.name);
    EXPECT_TRUE(get.count(path)) << path << " is not in api/Routes.cpp";
    EXPECT_EQ(dashboardAsset(path), &asset) << path;
  }
  EXPECT_EQ(dashboardAsset("/index.html"), nullptr);
  EXPECT_EQ(dashboardAsset("/api/v1/towers"), nullptr);
  EXPECT_EQ(dashboardAsset("/../app.js"), nullptr);
  EXPECT_EQ(dashboardAsset("app.js"), nullptr);
  EXPECT_EQ(dashboardAsset(""), nullptr);
}

TEST(DashboardTest, ThePageLoadsOnlyEmbeddedFilesAndHasNoInlineScript) {
  const std::string html(dashboardAsset("/")->bytes);
  const std::regex reference(R"re((src|href)="([^"]*)")re");
  int local = 0;
  for (std::sregex_iterator it(html.begin(), html.end(), reference), end; it != end; ++it) {
    const std::string target = (*it)[2];
    if (target == "#") continue;
    ++local;
    EXPECT_NE(dashboardAsset(target), nullptr) << target << " is not embedded";
  }
  EXPECT_GE(local, 3);
  const std::regex script_tag("<script([^>]*)>");
  for (std::sregex_iterator it(html.begin(), html.end(), script_tag), end; it != end; ++it) {
    EXPECT_NE((*it)[1].str().find("src=\"/"), std::string::npos) << "inline <script>";
  }
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(\son[a-z]+\s*=)"))) << "inline handler";
}

TEST(DashboardTest, TheScriptNeverWritesServerTextAsMarkup) {
  for (const char* script : {"/app.js", "/erection.js"}) {
    const std::string code(dashboardAsset(script)->bytes);
    for (const char* sink : {"innerHTML", "outerHTML", "insertAdjacentHTML", "document.write",
                             "eval(", "new Function"}) {
      EXPECT_EQ(code.find(sink), std::string::npos) << script << ": " << sink;
    }
  }
  const std::string js(dashboardAsset("/app.js")->bytes);
  EXPECT_NE(js.find("sessionStorage"), std::string::npos);
  EXPECT_NE(js.find("Authorization: `Bearer ${t}`"), std::string::npos);
}

TEST(DashboardTest, ContentTypesByExtension) {
  EXPECT_EQ(webContentType("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(webContentType("app.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(webContentType("style.css"), "text/css; charset=utf-8");
  EXPECT_EQ(webContentType("favicon.svg"), "image/svg+xml");
  EXPECT_EQ(webContentType("blob.bin"), "application/octet-stream");
}

TEST(DashboardTest, ServesWithCspCacheControlAndEtag) {
  httplib::Request req;
  req.path = "/app.js";
  httplib::Response res;
  serveDashboard(req, res);
  EXPECT_EQ(res.status, 200);
  EXPECT_EQ(res.get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(res.body, dashboardAsset("/app.js")->bytes);
  EXPECT_EQ(res.get_header_value("Cache-Control"), "no-cache");
  EXPECT_EQ(res.get_header_value("X-Content-Type-Options"), "nosniff");
  const std::string csp = res.get_header_value("Content-Security-Policy");
  EXPECT_NE(csp.find("script-src 'self'"), std::string::npos);
  EXPECT_EQ(csp.find("unsafe-inline"), std::string::npos);
  const std::string etag = res.get_header_value("ETag");
  EXPECT_TRUE(std::regex_match(etag, std::regex(R"("[0-9a-f]{32}")"))) << etag;

  httplib::Request again;
  again.path = "/app.js";
  again.headers.emplace("If-None-Match", etag);
  httplib::Response cached;
  serveDashboard(again, cached);
  EXPECT_EQ(cached.status, 304);
  EXPECT_TRUE(cached.body.empty());

  httplib::Request page;
  page.path = "/";
  httplib::Response other;
  serveDashboard(page, other);
  EXPECT_NE(other.get_header_value("ETag"), etag);
  EXPECT_EQ(other.get_header_value("Content-Type"), "text/html; charset=utf-8");
}

TEST(DashboardTest, UnknownPathIsA404) {
  httplib::Request req;
  req.path = "/nope.js";
  httplib::Response res;
  try {
    serveDashboard(req, res);
    FAIL() << "no ApiError";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 404);
  }
}

}  // namespace
}  // namespace towerscan::api
