// The API's contract over real HTTP against `towerscan serve` (issue 19): unknown query
// parameters and malformed ids are 400s, HEAD answers wherever GET does, problem types are
// URIs, the listings filter and page by cursor, links lead from a scan and an upload to
// their checks, and reports and pictures carry ETags.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-token-contract";

json problemOf(const httplib::Result& res, int status) {
  EXPECT_TRUE(res);
  if (!res) return nullptr;
  EXPECT_EQ(res->status, status) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  return json::parse(res->body, nullptr, false);
}

std::string typeOf(const httplib::Result& res, int status) {
  return problemOf(res, status).value("type", "");
}

struct ContractTest : BackendTest {};

TEST_P(ContractTest, UnknownQueryParametersAndMalformedIdsAre400) {
  ServerProcess server(dir / "var", kToken);
  auto client = server.client();
  // Before, `jobs?scan=1` listed every job.
  auto unknown = client.Get("/api/v1/jobs?scan=1");
  const json problem = problemOf(unknown, 400);
  EXPECT_EQ(problem["type"], "urn:towerscan:problem:unknown-parameter");
  EXPECT_NE(problem["detail"].get<std::string>().find("\"scan\""), std::string::npos);
  EXPECT_EQ(typeOf(client.Get("/api/v1/jobs?state=queued&state=failed"), 400),
            "urn:towerscan:problem:unknown-parameter");
  EXPECT_EQ(typeOf(client.Get("/healthz?verbose=1"), 400),
            "urn:towerscan:problem:unknown-parameter");
  auto filtered = client.Get("/api/v1/jobs?scan_id=1");
  ASSERT_TRUE(filtered);
  EXPECT_EQ(filtered->status, 200) << filtered->body;

  for (const char* path : {"/api/v1/jobs/abc", "/api/v1/jobs/0", "/api/v1/jobs/-1",
                           "/api/v1/scans/x/analysis", "/api/v1/assembly-checks/1e3"}) {
    EXPECT_EQ(typeOf(client.Get(path), 400), "urn:towerscan:problem:bad-request") << path;
  }
  EXPECT_EQ(typeOf(client.Get("/api/v1/jobs/99"), 404), "urn:towerscan:problem:not-found");
  EXPECT_EQ(typeOf(client.Get("/api/v1/nothing"), 404), "urn:towerscan:problem:not-found");

  // An upload with a parameter it does not take is refused before a scan is stored, and the
  // connection stays usable (the body was drained).
  auto upload = client.Put("/api/v1/scans?tower=T&segment=S&units=mm&colour=red",
                           std::string(1000, '1'), "application/octet-stream");
  EXPECT_EQ(typeOf(upload, 400), "urn:towerscan:problem:unknown-parameter");
  const json scans = body(client.Get("/api/v1/scans"));
  EXPECT_TRUE(scans["scans"].empty()) << scans.dump();
}

TEST_P(ContractTest, HeadAnswersWhereGetDoesAndVersionMatchesTheBinary) {
  ServerProcess server(dir / "var", kToken);
  auto client = server.client();
  auto get = client.Get("/api/v1/version");
  const json version = body(get);
  const std::string out = dir.path() / "version.txt";
  ASSERT_EQ(std::system((towerscanBinary().string() + " --version > " + out).c_str()), 0);
  EXPECT_EQ("towerscan " + version["version"].get<std::string>() + "\n", readFile(out));
  EXPECT_EQ(version["api"], "v1");

  auto head = client.Head("/api/v1/version");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_TRUE(head->body.empty());
  EXPECT_EQ(head->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(head->get_header_value("Content-Length"), std::to_string(get->body.size()));
  auto missing = client.Head("/api/v1/jobs/99");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  auto wrong = client.Delete("/api/v1/version");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 405);
  EXPECT_EQ(wrong->get_header_value("Allow"), "GET, HEAD");
  EXPECT_EQ(typeOf(wrong, 405), "urn:towerscan:problem:method-not-allowed");
}

// Uploads the synthetic pair as S13 and S14 (orders 13 and 14) of T1, waits for both
// analyses and returns the upload replies.
std::pair<json, json> analysedPair(httplib::Client& client) {
  const SynthPair& p = synthPair();
  json a = putScan(client, "tower=T1&segment=S13&order=13&units=mm", p.upper_bytes);
  json b = putScan(client, "tower=T1&segment=S14&order=14&units=mm", p.lower_bytes);
  EXPECT_EQ(waitForJob(client, a["job_id"])["state"], "succeeded");
  EXPECT_EQ(waitForJob(client, b["job_id"])["state"], "succeeded");
  return {a, b};
}

// The ids of every row of a listing, following links.next from `link`.
std::vector<std::int64_t> allIds(httplib::Client& client, std::string link, const char* key,
                                 int* pages = nullptr) {
  std::vector<std::int64_t> ids;
  for (int page = 0; page < 20; ++page) {
    const json doc = body(client.Get(link));
    for (const json& row : doc[key]) ids.push_back(row["id"]);
    if (pages) *pages = page + 1;
    if (doc["links"]["next"].is_null()) return ids;
    link = doc["links"]["next"];
  }
  ADD_FAILURE() << "more than 20 pages";
  return ids;
}

// Waits until the listing at `link` has `count` rows none of which is pending.
json settledChecks(httplib::Client& client, const std::string& link, std::size_t count) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  json doc;
  while (std::chrono::steady_clock::now() < deadline) {
    doc = body(client.Get(link));
    bool settled = doc["assembly_checks"].size() == count;
    for (const json& c : doc["assembly_checks"]) settled = settled && c["state"] != "pending";
    if (settled) return doc;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ADD_FAILURE() << "no " << count << " settled checks at " << link << ": " << doc.dump();
  return doc;
}

TEST_P(ContractTest, ListingsFilterPageByCursorAndLinkScansToTheirChecks) {
  const SynthPair& p = synthPair();
  ServerProcess server(dir / "var", kToken, {"--workers", "2", "--threads-per-job", "1"});
  auto client = server.client();
  const auto [a, b] = analysedPair(client);
  // Without an order no automatic check will pair the scan: no link to one.
  const json c = putScan(client, "tower=T2&segment=X&units=mm", p.lower_bytes);
  EXPECT_EQ(a["links"]["assembly_checks"], "/api/v1/assembly-checks?scan_id=1");
  EXPECT_FALSE(c["links"].contains("assembly_checks")) << c.dump();
  settledChecks(client, b["links"]["assembly_checks"], 1);
  // A re-scan of S14 supersedes scan 2 and its check; its own check is made, under a
  // tolerance every pair meets.
  auto tolerance =
      client.Put("/api/v1/towers/T1", R"({"tolerance_mm": 100000})", "application/json");
  ASSERT_TRUE(tolerance && tolerance->status == 200);
  const json d = putScan(client, "tower=T1&segment=S14&order=14&units=mm", p.lower_bytes);
  ASSERT_EQ(waitForJob(client, d["job_id"])["state"], "succeeded");
  const json checks = settledChecks(client, "/api/v1/assembly-checks?tower=T1", 2);
  EXPECT_EQ(waitForJob(client, c["job_id"])["state"], "succeeded");

  using Ids = std::vector<std::int64_t>;
  EXPECT_EQ(allIds(client, "/api/v1/scans", "scans"), (Ids{1, 2, 3, 4}));
  int pages = 0;
  EXPECT_EQ(allIds(client, "/api/v1/scans?tower=T1&limit=1", "scans", &pages), (Ids{1, 2, 4}));
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(allIds(client, "/api/v1/scans?segment=S14", "scans"), (Ids{2, 4}));
  EXPECT_EQ(allIds(client, "/api/v1/scans?current=false", "scans"), (Ids{2}));
  EXPECT_EQ(allIds(client, "/api/v1/scans?tower=T1&current=true", "scans"), (Ids{1, 4}));
  EXPECT_EQ(allIds(client, "/api/v1/scans?state=succeeded&tower=T1", "scans"), (Ids{1, 2, 4}));
  EXPECT_EQ(allIds(client, "/api/v1/scans?state=failed", "scans"), Ids{});
  EXPECT_EQ(typeOf(client.Get("/api/v1/scans?current=yes"), 400),
            "urn:towerscan:problem:bad-request");
  EXPECT_EQ(typeOf(client.Get("/api/v1/scans?cursor=abc"), 400),
            "urn:towerscan:problem:bad-request");
  EXPECT_EQ(typeOf(client.Get("/api/v1/scans?within_tolerance=true"), 400),
            "urn:towerscan:problem:unknown-parameter");
  // The next link carries the filters on.
  const json first = body(client.Get("/api/v1/scans?tower=T1&limit=1"));
  EXPECT_EQ(first["links"]["next"], "/api/v1/scans?cursor=1&limit=1&tower=T1");

  ASSERT_EQ(checks["assembly_checks"].size(), 2u);
  const std::int64_t old_check = checks["assembly_checks"][0]["id"];
  const std::int64_t new_check = checks["assembly_checks"][1]["id"];
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?current=true", "assembly_checks"),
            (Ids{new_check}));
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?current=false", "assembly_checks"),
            (Ids{old_check}));
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?scan_id=2", "assembly_checks"),
            (Ids{old_check}));
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?segment=S13&limit=1", "assembly_checks"),
            (Ids{old_check, new_check}));
  // The old check's verdict under the default 10 mm is the pair's; the new one's is a pass.
  const bool old_within = checks["assembly_checks"][0]["within_tolerance"];
  EXPECT_TRUE(checks["assembly_checks"][1]["within_tolerance"].get<bool>());
  const Ids passed = old_within ? Ids{old_check, new_check} : Ids{new_check};
  const Ids missed = old_within ? Ids{} : Ids{old_check};
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?within_tolerance=true", "assembly_checks"),
            passed);
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?within_tolerance=false", "assembly_checks"),
            missed);
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?state=pending", "assembly_checks"), Ids{});
  EXPECT_EQ(allIds(client, "/api/v1/assembly-checks?tower=T2", "assembly_checks"), Ids{});

  // A scan links to its checks.
  const json scan = body(client.Get("/api/v1/scans/4"));
  EXPECT_EQ(allIds(client, scan["links"]["assembly_checks"], "assembly_checks"), (Ids{new_check}));
  // Jobs filter by scan.
  const json jobs = body(client.Get("/api/v1/jobs?scan_id=2"));
  ASSERT_EQ(jobs["jobs"].size(), 1u);
  EXPECT_EQ(jobs["jobs"][0]["scan_id"], 2);
  EXPECT_EQ(jobs["total"], 1);

  // Ids are integers everywhere, the report's faces included.
  const json report = body(client.Get("/api/v1/assembly-checks/" + std::to_string(new_check)));
  EXPECT_EQ(report["upper"]["scan"], report["upper_scan"]);
  EXPECT_EQ(report["lower"]["scan"], 4);
  EXPECT_TRUE(report["lower"]["scan"].is_number_integer());
}

TEST_P(ContractTest, ReportsAndPicturesAnswerNotModifiedToTheirETag) {
  ServerProcess server(dir / "var", kToken, {"--workers", "2", "--threads-per-job", "1"});
  auto client = server.client();
  analysedPair(client);
  const json checks = settledChecks(client, "/api/v1/assembly-checks", 1);
  ASSERT_EQ(checks["assembly_checks"].size(), 1u);
  const std::string check = checks["assembly_checks"][0]["links"]["self"];

  std::set<std::string> tags;
  for (const std::string& path :
       {check, check + "/plot.svg", std::string("/api/v1/scans/1/analysis"),
        std::string("/api/v1/scans/2/faces/lower/plot.svg")}) {
    auto first = client.Get(path);
    ASSERT_TRUE(first);
    ASSERT_EQ(first->status, 200) << path;
    const std::string etag = first->get_header_value("ETag");
    ASSERT_EQ(etag.size(), 34u) << path << ": " << etag;
    tags.insert(etag);
    auto again = client.Get(path);
    EXPECT_EQ(again->get_header_value("ETag"), etag) << path << " is not stable";
    for (const std::string& match : {etag, "W/" + etag, "\"other\", " + etag, std::string("*")}) {
      auto cached = client.Get(path, {{"If-None-Match", match}});
      ASSERT_TRUE(cached);
      EXPECT_EQ(cached->status, 304) << path << " with " << match;
      EXPECT_TRUE(cached->body.empty());
      EXPECT_EQ(cached->get_header_value("ETag"), etag);
    }
    auto changed = client.Get(path, {{"If-None-Match", "\"0123\""}});
    EXPECT_EQ(changed->status, 200);
    EXPECT_EQ(changed->body, first->body);
    auto head = client.Head(path);
    ASSERT_TRUE(head);
    EXPECT_EQ(head->status, 200);
    EXPECT_EQ(head->get_header_value("ETag"), etag);
    EXPECT_TRUE(head->body.empty());
  }
  EXPECT_EQ(tags.size(), 4u) << "each document has its own ETag";
}

INSTANTIATE_TEST_SUITE_P(Backends, ContractTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
