// End-to-end: scans and checks that can be managed (delete, re-scan, kinds, next order,
// unknown keys) against the real `towerscan serve`.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-manage-token";

json towerChecks(httplib::Client& client, std::size_t at_least) {
  json checks;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  do {
    checks = body(client.Get("/api/v1/towers/T/assembly-checks"))["assembly_checks"];
  } while (checks.size() < at_least && std::chrono::steady_clock::now() < deadline);
  return checks;
}

struct ManageTest : BackendTest {};

// Orders 10 and 20 (nothing between) get an automatic check; a re-scan of S20 supersedes
// it; deleting the re-scan takes its job, check and file, and the old check is current again.
TEST_P(ManageTest, NextOrderReScanAndDelete) {
  const SynthPair& p = synthPair();
  ServerProcess server(data, kToken, {"--workers", "2", "--threads-per-job", "1"});
  auto client = server.client();
  const json s10 = putScan(client, "tower=T&segment=S10&order=10&units=mm", p.upper_bytes);
  const json s20 = putScan(client, "tower=T&segment=S20&order=20&units=mm", p.lower_bytes);
  ASSERT_EQ(waitForJob(client, s10["job_id"])["state"], "succeeded");
  ASSERT_EQ(waitForJob(client, s20["job_id"])["state"], "succeeded");
  json checks = towerChecks(client, 1);
  ASSERT_EQ(checks.size(), 1u) << checks.dump();
  EXPECT_EQ(checks[0]["upper_scan"], s10["scan_id"]);
  EXPECT_EQ(checks[0]["lower_scan"], s20["scan_id"]);
  EXPECT_EQ(checks[0]["kind"], "automatic");
  EXPECT_EQ(checks[0]["current"], true);
  EXPECT_EQ(checks[0]["segments"]["upper"]["segment"], "S10");
  EXPECT_EQ(checks[0]["segments"]["lower"]["segment"], "S20");
  const std::string first = checks[0]["links"]["self"];

  const json again = putScan(client, "tower=T&segment=S20&order=20&units=mm", p.lower_bytes);
  ASSERT_EQ(waitForJob(client, again["job_id"])["state"], "succeeded");
  checks = towerChecks(client, 2);
  ASSERT_EQ(checks.size(), 2u) << checks.dump();
  EXPECT_EQ(checks[0]["current"], false);
  EXPECT_EQ(checks[1]["current"], true);
  EXPECT_EQ(checks[1]["lower_scan"], again["scan_id"]);
  EXPECT_EQ(body(client.Get(first))["current"], false);

  const int files_before =
      static_cast<int>(std::distance(std::filesystem::directory_iterator(data / "scans"), {}));
  const std::string scan = "/api/v1/scans/" + std::to_string(again["scan_id"].get<int>());
  auto gone = client.Delete(scan);
  ASSERT_TRUE(gone);
  ASSERT_EQ(gone->status, 200) << gone->body;
  const json deleted = json::parse(gone->body);
  EXPECT_EQ(deleted["jobs"], 1);
  EXPECT_EQ(deleted["assembly_checks"], 1);
  EXPECT_EQ(deleted["files"], 1);
  EXPECT_EQ(client.Get(scan)->status, 404);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + std::to_string(again["job_id"].get<int>()))->status, 404);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(data / "scans"), {}),
            files_before - 1);
  checks = towerChecks(client, 1);
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_EQ(checks[0]["current"], true);
  EXPECT_EQ(client.Delete(scan)->status, 404);
}

// A manual check says so; an unknown key is refused by name, not taken as the default.
TEST_P(ManageTest, ManualChecksAndUnknownKeys) {
  const SynthPair& p = synthPair();
  ServerProcess server(data, kToken, {"--workers", "2", "--threads-per-job", "1"});
  auto client = server.client();
  const json a = putScan(client, "tower=T&segment=A&units=mm", p.upper_bytes);
  const json b = putScan(client, "tower=T&segment=B&units=mm", p.lower_bytes);
  ASSERT_EQ(waitForJob(client, a["job_id"])["state"], "succeeded");
  ASSERT_EQ(waitForJob(client, b["job_id"])["state"], "succeeded");
  auto refused = client.Post(
      "/api/v1/assembly-checks",
      json{{"upper_scan", a["scan_id"]}, {"lower_scan", b["scan_id"]}, {"tolerance", 20}}.dump(),
      "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 400);
  EXPECT_NE(json::parse(refused->body)["detail"].get<std::string>().find("\"tolerance\""),
            std::string::npos)
      << refused->body;
  auto made = client.Post(
      "/api/v1/assembly-checks",
      json{{"upper_scan", a["scan_id"]}, {"lower_scan", b["scan_id"]}, {"tolerance_mm", 20}}.dump(),
      "application/json");
  ASSERT_TRUE(made);
  ASSERT_EQ(made->status, 201) << made->body;
  const json check = json::parse(made->body);
  EXPECT_EQ(check["kind"], "manual");
  EXPECT_EQ(check["current"], true);
  EXPECT_EQ(check["tolerance_mm"], 20.0);
  EXPECT_EQ(check["segments"]["upper"]["segment"], "A");
}

// While its job runs a scan is not deleted (409 naming the job); cancelled, it is.
TEST_P(ManageTest, DeleteWaitsForARunningJobToBeCancelled) {
  const SynthPair& p = synthPair();
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const json a = putScan(client, "tower=T&segment=A&units=mm", p.upper_bytes);
  const std::string scan = "/api/v1/scans/" + std::to_string(a["scan_id"].get<int>());
  const std::string job = "/api/v1/jobs/" + std::to_string(a["job_id"].get<int>());
  const json seen = pollJob(
      client, a["job_id"], [](const json& j) { return j.value("state", "") != "queued"; },
      std::chrono::seconds(30));
  auto res = client.Delete(scan);
  ASSERT_TRUE(res);
  // The job can finish before the DELETE on a quiet machine: then the scan simply goes.
  if (seen["state"] == "running" && res->status == 409) {
    EXPECT_NE(json::parse(res->body)["detail"].get<std::string>().find("cancel it first (DELETE " +
                                                                       job + ")"),
              std::string::npos)
        << res->body;
    EXPECT_EQ(client.Get(scan)->status, 200);
    client.Delete(job);
    (void)waitForJob(client, a["job_id"], std::chrono::seconds(60));
    res = client.Delete(scan);
    ASSERT_TRUE(res);
  }
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(client.Get(scan)->status, 404);
}

INSTANTIATE_TEST_SUITE_P(Backends, ManageTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
