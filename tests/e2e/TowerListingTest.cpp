// Cursor paging of GET /api/v1/towers and of a tower's segments and assembly checks, over
// real HTTP against `towerscan serve`: each list keeps its order across pages, a row added
// before the cursor neither shifts nor repeats the next page, and a foreign cursor is a 400.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-token-tower-listing";

// The `key` of every row on every page from `first`, following links.next; also checks each
// page's size against `limit`.
std::vector<json> allPages(httplib::Client& client, const std::string& first,
                           const std::string& list, const std::string& key, int limit) {
  std::vector<json> values;
  json page = body(client.Get(first));
  for (int pages = 0; pages < 20; ++pages) {
    EXPECT_EQ(page["limit"], limit);
    EXPECT_LE(page[list].size(), static_cast<std::size_t>(limit));
    for (const auto& row : page[list]) values.push_back(row[key]);
    if (page["links"]["next"].is_null()) return values;
    EXPECT_EQ(page[list].size(), static_cast<std::size_t>(limit));
    page = body(client.Get(page["links"]["next"].get<std::string>()));
  }
  ADD_FAILURE() << "more than 20 pages";
  return values;
}

struct TowerListing : BackendTest {};

TEST_P(TowerListing, TowersPageByNameAndACursorIsNotShiftedByANewTower) {
  ServerProcess server(dir / "var", kToken, {"--workers", "1"});
  auto client = server.client();
  for (const std::string name : {"C", "A", "B"}) {
    ASSERT_EQ(
        client.Put("/api/v1/towers/" + name, R"({"tolerance_mm": 5})", "application/json")->status,
        200);
  }
  EXPECT_EQ(allPages(client, "/api/v1/towers?limit=2", "towers", "name", 2),
            (std::vector<json>{"A", "B", "C"}));

  const json first = body(client.Get("/api/v1/towers?limit=2"));
  ASSERT_EQ(first["towers"].size(), 2u);
  EXPECT_EQ(first["links"]["self"], "/api/v1/towers?limit=2");
  ASSERT_TRUE(first["links"]["next"].is_string());
  // "AA" sorts before the cursor's tower (B): the next page neither repeats B nor misses C.
  ASSERT_EQ(client.Put("/api/v1/towers/AA", R"({"tolerance_mm": 5})", "application/json")->status,
            200);
  const json second = body(client.Get(first["links"]["next"].get<std::string>()));
  ASSERT_EQ(second["towers"].size(), 1u);
  EXPECT_EQ(second["towers"][0]["name"], "C");
  EXPECT_TRUE(second["links"]["next"].is_null());
  EXPECT_EQ(body(client.Get("/api/v1/towers"))["towers"].size(), 4u);

  EXPECT_EQ(client.Get("/api/v1/towers?cursor=abc")->status, 400);
  EXPECT_EQ(client.Get("/api/v1/towers?cursor=999999")->status, 400);
  EXPECT_EQ(client.Get("/api/v1/towers?limit=0")->status, 400);
  EXPECT_EQ(client.Get("/api/v1/towers?page=2")->status, 400);
}

TEST_P(TowerListing, SegmentsPageByOrderAndChecksByAge) {
  ServerProcess server(dir / "var", kToken, {"--workers", "1", "--threads-per-job", "1"});
  auto client = server.client();
  const SynthPair& pair = synthPair();
  // Uploaded out of order; the segment without an order lists last.
  std::vector<std::int64_t> scans;
  for (const std::string segment : {"S3&order=3", "S1&order=1", "Loose", "S2&order=2"}) {
    scans.push_back(
        putScan(client, "tower=T&units=mm&segment=" + segment, pair.upper_bytes)["scan_id"]);
  }
  EXPECT_EQ(allPages(client, "/api/v1/towers/T/segments?limit=3", "segments", "name", 3),
            (std::vector<json>{"S1", "S2", "S3", "Loose"}));
  const json segments = body(client.Get("/api/v1/towers/T/segments?limit=1"));
  EXPECT_EQ(segments["tower"], "T");
  EXPECT_EQ(segments["segments"][0]["scans"].size(), 1u);
  EXPECT_EQ(client.Get("/api/v1/towers/T/segments?cursor=x")->status, 400);
  EXPECT_EQ(client.Get("/api/v1/towers/nope/segments?limit=1")->status, 404);

  // Three manual checks of S1 against S2, made before the analyses (pending).
  std::vector<json> made;
  for (int i = 0; i < 3; ++i) {
    const json request = {{"upper_scan", scans[1]}, {"lower_scan", scans[3]}};
    auto res = client.Post("/api/v1/assembly-checks", request.dump(), "application/json");
    ASSERT_TRUE(res);
    ASSERT_TRUE(res->status == 201 || res->status == 202) << res->body;
    made.push_back(json::parse(res->body)["id"]);
  }
  const std::vector<json> listed =
      allPages(client, "/api/v1/towers/T/assembly-checks?limit=2", "assembly_checks", "id", 2);
  // An automatic check may join them once S1 and S2 are analysed: it is newer than all three.
  ASSERT_GE(listed.size(), 3u);
  EXPECT_EQ(std::vector<json>(listed.begin(), listed.begin() + 3), made);
  EXPECT_EQ(client.Get("/api/v1/towers/T/assembly-checks?cursor=-1")->status, 400);
}

INSTANTIATE_TEST_SUITE_P(Backends, TowerListing, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
