#include "api/Routes.h"

#include "api/Http.h"
#include "storage/SharedDirStore.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <sstream>

namespace towerscan::api {
namespace {

// "GET /api/v1/jobs/{id}" for every operation under `paths:` in openapi.yaml.
std::set<std::string> documentedOperations() {
  std::istringstream lines(testing::readFile(testing::sourceDir() / "openapi.yaml"));
  const std::regex path_key(R"(^  (/[^:]*):\s*$)");
  const std::regex method_key(R"(^    (get|post|put|patch|delete|options):)");
  std::set<std::string> operations;
  std::string line;
  std::string path;
  bool in_paths = false;
  while (std::getline(lines, line)) {
    std::smatch m;
    if (line.rfind("paths:", 0) == 0) {
      in_paths = true;
    } else if (!line.empty() && line[0] != ' ') {
      in_paths = false;
    } else if (in_paths && std::regex_match(line, m, path_key)) {
      path = m[1];
    } else if (in_paths && !path.empty() && std::regex_search(line, m, method_key)) {
      std::string method = m[1];
      for (auto& c : method) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      operations.insert(method + " " + path);
    }
  }
  return operations;
}

TEST(RoutesTest, OpenApiDocumentsExactlyTheRegisteredRoutes) {
  std::set<std::string> registered;
  for (const Route& r : routes())
    registered.insert(std::string(methodName(r.method)) + " " + std::string(r.path));
  EXPECT_EQ(registered.size(), routes().size()) << "a route is listed twice";
  EXPECT_EQ(documentedOperations(), registered);
}

TEST(RoutesTest, PatternsMatchIdsFacesAndEncodedTowers) {
  const std::regex job(routePattern("/api/v1/jobs/{id}"));
  EXPECT_TRUE(std::regex_match("/api/v1/jobs/12", job));
  // Any one segment: the handler answers 400 for an id that is not a positive integer.
  EXPECT_TRUE(std::regex_match("/api/v1/jobs/x", job));
  EXPECT_FALSE(std::regex_match("/api/v1/jobs/12/retry", job));
  const std::regex contour(routePattern("/api/v1/scans/{id}/faces/{face}/contour"));
  EXPECT_TRUE(std::regex_match("/api/v1/scans/3/faces/upper/contour", contour));
  EXPECT_FALSE(std::regex_match("/api/v1/scans/3/faces/side/contour", contour));
  const std::regex tower(routePattern("/api/v1/towers/{tower}/segments"));
  EXPECT_TRUE(std::regex_match("/api/v1/towers/../../etc/segments", tower));
}

TEST(RoutesTest, EveryRouteHasAHandler) {
  testing::TempDir dir;
  const storage::SharedDirStore files(dir.path());
  storage::Store store(storage::DataDir(dir.path()).databasePath());
  ApiContext context{store, files, {}, {}, {}, {}, {}};
  httplib::Server server;
  EXPECT_NO_THROW(mountApi(server, context));
}

TEST(RoutesTest, TokensCompareByValue) {
  EXPECT_TRUE(tokenMatches("s3cret", "s3cret"));
  EXPECT_FALSE(tokenMatches("s3cres", "s3cret"));
  EXPECT_FALSE(tokenMatches("s3cret-longer", "s3cret"));
  EXPECT_FALSE(tokenMatches("", "s3cret"));
}

}  // namespace
}  // namespace towerscan::api
