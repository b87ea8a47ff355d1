// End-to-end tests of `towerscan serve`: the real process, real HTTP, a temporary data dir.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-token-7f3a";

// One synthetic pair (the default scene at 200k points) and its CLI report, made once for
// the whole suite.
struct Pair {
  TempDir dir;
  std::filesystem::path upper;
  std::filesystem::path lower;
  std::string upper_bytes;
  std::string lower_bytes;
  int cli_exit = -1;
  json cli_report;
};

const Pair& pair() {
  static const std::unique_ptr<Pair> made = [] {
    auto p = std::make_unique<Pair>();
    const auto out = p->dir / "pair";
    const std::string bin = towerscanBinary().string();
    const std::string synth =
        bin + " synth " + out.string() + " --points 200000 --seed 1 2>/dev/null >/dev/null";
    if (std::system(synth.c_str()) != 0) throw std::runtime_error("synth failed");
    p->upper = out / "upper.ply";
    p->lower = out / "lower.ply";
    p->upper_bytes = readFile(p->upper);
    p->lower_bytes = readFile(p->lower);
    const auto report = p->dir / "check.json";
    const std::string check = bin + " check " + p->upper.string() + " " + p->lower.string() +
                              " --json > " + report.string() + " 2>/dev/null";
    p->cli_exit = WEXITSTATUS(std::system(check.c_str()));
    const std::string text = readFile(report);
    if (!text.empty()) p->cli_report = json::parse(text, nullptr, false);
    return p;
  }();
  return *made;
}

bool cliChecked() {
  return pair().cli_report.is_object() && pair().cli_report.contains("pairs");
}

std::string scansUrl(const std::string& query) {
  return "/api/v1/scans?" + query;
}

json upload(httplib::Client& client, const std::string& query, const std::string& bytes,
            int expected_status = 202, httplib::Headers headers = {}) {
  auto res = client.Put(scansUrl(query), headers, bytes, "application/octet-stream");
  EXPECT_TRUE(res) << "upload failed";
  if (!res) return nullptr;
  EXPECT_EQ(res->status, expected_status) << res->body;
  if (expected_status >= 400) {
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  }
  return json::parse(res->body);
}

void expectProblem(const json& problem, int status) {
  EXPECT_EQ(problem.value("status", 0), status) << problem.dump();
  EXPECT_FALSE(problem.value("detail", "").empty());
  EXPECT_FALSE(problem.value("title", "").empty());
}

struct ServiceTest : BackendTest {};

TEST_P(ServiceTest, UploadPollAnalyseCheckAndRestartKeepsEverything) {
  const Pair& p = pair();
  json check_doc;
  std::int64_t upper_scan = 0;
  std::int64_t lower_scan = 0;
  {
    ServerProcess server(data, kToken, {"--workers", "2", "--threads-per-job", "1"});
    auto client = server.client();
    const json a = upload(client, "tower=T1&segment=S13&order=13&units=mm", p.upper_bytes);
    const json b = upload(client, "tower=T1&segment=S14&order=14&units=mm", p.lower_bytes);
    upper_scan = a["scan_id"];
    lower_scan = b["scan_id"];
    EXPECT_EQ(a["links"]["job"], "/api/v1/jobs/" + std::to_string(a["job_id"].get<int>()));
    const json job_a = waitForJob(client, a["job_id"]);
    const json job_b = waitForJob(client, b["job_id"]);
    ASSERT_FALSE(job_a.is_null());
    ASSERT_EQ(job_a["state"], "succeeded") << job_a.dump();
    ASSERT_EQ(job_b["state"], "succeeded") << job_b.dump();
    ASSERT_TRUE(cliChecked()) << "towerscan check exited " << p.cli_exit;

    const json analysis =
        body(client.Get("/api/v1/scans/" + std::to_string(upper_scan) + "/analysis"));
    EXPECT_TRUE(analysis.contains("upper"));
    EXPECT_TRUE(analysis.contains("timings_ms"));
    auto contour =
        client.Get("/api/v1/scans/" + std::to_string(upper_scan) + "/faces/upper/contour");
    ASSERT_TRUE(contour);
    EXPECT_EQ(contour->status, 200);

    // The check between adjacent segments was created by itself.
    json checks;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    do {
      checks = body(client.Get("/api/v1/towers/T1/assembly-checks"));
    } while (checks["assembly_checks"].empty() && std::chrono::steady_clock::now() < deadline);
    ASSERT_EQ(checks["assembly_checks"].size(), 1u);
    const json& auto_check = checks["assembly_checks"][0];
    EXPECT_EQ(auto_check["upper_scan"], upper_scan);
    EXPECT_EQ(auto_check["lower_scan"], lower_scan);
    // Asking again computes at once.
    auto res = client.Post(
        "/api/v1/assembly-checks",
        json{{"upper_scan", upper_scan}, {"lower_scan", lower_scan}, {"tolerance_mm", 10}}.dump(),
        "application/json");
    ASSERT_TRUE(res);
    check_doc = json::parse(res->body);
    ASSERT_EQ(res->status, 201) << res->body;
    EXPECT_EQ(res->get_header_value("Location"),
              "/api/v1/assembly-checks/" + std::to_string(check_doc["id"].get<int>()));
    // The same report as `towerscan check --json` for the same pair.
    ASSERT_EQ(check_doc["pairs"].size(), 4u);
    ASSERT_EQ(p.cli_report["pairs"].size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(check_doc["pairs"][i]["corner"], p.cli_report["pairs"][i]["corner"]);
      EXPECT_NEAR(check_doc["pairs"][i]["error_mm"].get<double>(),
                  p.cli_report["pairs"][i]["error_mm"].get<double>(), 1e-3);
    }
    EXPECT_EQ(check_doc["within_tolerance"], p.cli_report["within_tolerance"]);
    EXPECT_EQ(check_doc["segments"]["upper"]["segment"], "S13");
    EXPECT_TRUE(check_doc.contains("created_at"));
    const json fetched = body(client.Get(check_doc["links"]["self"].get<std::string>()));
    EXPECT_EQ(fetched["pairs"], check_doc["pairs"]);
    EXPECT_EQ(server.terminate(), 0) << server.log();
  }

  // A restart keeps scans, jobs and checks.
  ServerProcess again(data, kToken);
  auto client = again.client();
  const json scan = body(client.Get("/api/v1/scans/" + std::to_string(upper_scan)));
  EXPECT_EQ(scan["tower"], "T1");
  EXPECT_EQ(scan["segment"], "S13");
  EXPECT_EQ(scan["size_bytes"], p.upper_bytes.size());
  const json jobs = body(client.Get("/api/v1/jobs"));
  EXPECT_EQ(jobs["total"], 2);
  const json segments = body(client.Get("/api/v1/towers/T1/segments"));
  ASSERT_EQ(segments["segments"].size(), 2u);
  EXPECT_EQ(segments["segments"][0]["name"], "S13");
  EXPECT_EQ(segments["segments"][0]["scans"][0]["id"], upper_scan);
  if (check_doc.contains("pairs")) {
    const json fetched = body(client.Get(check_doc["links"]["self"].get<std::string>()));
    EXPECT_EQ(fetched["pairs"], check_doc["pairs"]);
  }
  // The records were where the backend keeps them.
  EXPECT_EQ(std::filesystem::exists(data / "towerscan.db"), GetParam() == storage::Backend::Sqlite);
}

TEST_P(ServiceTest, KilledDuringAJobTheJobFinishesAfterRestart) {
  const Pair& p = pair();
  std::int64_t job_id = 0;
  bool killed_while_running = false;
  {
    ServerProcess server(data, kToken, {"--workers", "1"});
    auto client = server.client();
    const json a = upload(client, "tower=T&segment=A&units=mm", p.upper_bytes);
    job_id = a["job_id"];
    const json seen = pollJob(
        client, job_id, [](const json& j) { return j.value("state", "") != "queued"; },
        std::chrono::seconds(30));
    killed_while_running = seen["state"] == "running";
    server.kill9();
  }
  ServerProcess again(data, kToken, {"--workers", "1"});
  auto client = again.client();
  const json done = waitForJob(client, job_id);
  EXPECT_TRUE(done["state"] == "succeeded" || done["state"] == "failed") << done.dump();
  if (done["state"] == "failed") {
    EXPECT_FALSE(done.value("error", "").empty());
  }
  // The job can beat a 20 ms poll on a quiet machine; when it was caught running, it ran again.
  if (killed_while_running) {
    EXPECT_EQ(done["attempts"], 2);
    // SQLite re-queues it at start; on PostgreSQL it is taken when its lease lapses.
    if (GetParam() == storage::Backend::Sqlite) {
      EXPECT_NE(again.log().find("re-queued 1 job"), std::string::npos) << again.log();
    }
  }
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
}

TEST_P(ServiceTest, IdempotentRetryReturnsTheFirstAnswer) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  std::string xyz;
  for (int i = 0; i < 2000; ++i)
    xyz += std::to_string(i % 50) + " " + std::to_string(i / 50) + " 0\n";
  const httplib::Headers key = {{"Idempotency-Key", "retry-123"}};
  auto first = client.Put(scansUrl("tower=T&segment=S&units=m"), key, xyz, "text/plain");
  auto second = client.Put(scansUrl("tower=T&segment=S&units=m"), key, xyz, "text/plain");
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->status, 202);
  EXPECT_EQ(second->status, first->status);
  EXPECT_EQ(second->body, first->body);
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 1);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(data / "scans"),
                          std::filesystem::directory_iterator()),
            1);
}

TEST_P(ServiceTest, BadUploadsGetProblemsOrAFailedJobAndTheServerStaysUp) {
  const Pair& p = pair();
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  expectProblem(upload(client, "tower=T&segment=S&units=mm", "", 400), 400);
  expectProblem(upload(client, "tower=T&segment=S&units=mm", "\x01\x02garbage\xff", 422), 422);
  expectProblem(upload(client, "segment=S&units=mm", "1 2 3\n", 400), 400);
  const json no_segment = upload(client, "tower=T&units=mm", "1 2 3\n", 400);
  EXPECT_EQ(no_segment["detail"], "segment is required");
  expectProblem(upload(client, "tower=T&segment=S", "1 2 3\n", 400), 400);
  const json wrong = upload(client, "tower=T&segment=S&units=mm&format=ply", "1 2 3\n4 5 6\n", 422);
  EXPECT_NE(wrong["detail"].get<std::string>().find("ply"), std::string::npos) << wrong.dump();
  EXPECT_NE(wrong["detail"].get<std::string>().find("xyz"), std::string::npos) << wrong.dump();
  expectProblem(upload(client, "tower=T&segment=S&units=mm&format=docx", "1 2 3\n", 400), 400);

  // A truncated PLY passes the sniff; its job fails with the reader's reason.
  const json truncated = upload(client, "tower=T&segment=S&units=mm",
                                p.upper_bytes.substr(0, p.upper_bytes.size() / 3));
  const json job = waitForJob(client, truncated["job_id"]);
  EXPECT_EQ(job["state"], "failed");
  const std::string reason = job.value("error", "");
  EXPECT_FALSE(reason.empty());
  EXPECT_EQ(reason.find(data.string()), std::string::npos) << "no server paths: " << reason;

  auto not_ready =
      client.Get("/api/v1/scans/" + std::to_string(truncated["scan_id"].get<int>()) + "/analysis");
  ASSERT_TRUE(not_ready);
  EXPECT_EQ(not_ready->status, 409);
  expectProblem(body(not_ready), 409);

  auto missing = client.Get("/api/v1/scans/999");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  expectProblem(body(missing), 404);
  auto method = client.Delete("/api/v1/towers");
  ASSERT_TRUE(method);
  EXPECT_EQ(method->status, 405);
  auto nested = client.Post("/api/v1/assembly-checks", std::string(5000, '['), "application/json");
  ASSERT_TRUE(nested);
  EXPECT_EQ(nested->status, 400);

  EXPECT_TRUE(server.alive());
  auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
}

TEST_P(ServiceTest, WithoutTheTokenOnlyHealthAnswers) {
  ServerProcess server(data, kToken);
  auto anonymous = server.anonymousClient();
  auto res = anonymous.Get("/api/v1/towers");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_FALSE(res->get_header_value("X-Request-Id").empty());
  auto upload_res = anonymous.Put(scansUrl("tower=T&segment=S&units=mm"), "1 2 3\n", "text/plain");
  ASSERT_TRUE(upload_res);
  EXPECT_EQ(upload_res->status, 401);
  anonymous.set_default_headers({{"Authorization", "Bearer wrong"}});
  auto wrong = anonymous.Get("/api/v1/jobs");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  anonymous.set_default_headers({{"Authorization", "Basic " + kToken}});
  auto basic = anonymous.Get("/api/v1/jobs");
  ASSERT_TRUE(basic);
  EXPECT_EQ(basic->status, 401);
  auto health = server.anonymousClient().Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
}

TEST_P(ServiceTest, HostileNamesAreStoredAsNamesAndTouchNoPath) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const json a =
      upload(client, "tower=..%2F..%2Fetc&segment=..%2Fx%27%3B%20DROP%20TABLE%20scans&units=mm",
             "1 2 3\n4 5 6\n");
  const json scan = body(client.Get(a["links"]["scan"].get<std::string>()));
  EXPECT_EQ(scan["tower"], "../../etc");
  EXPECT_EQ(scan["segment"], "../x'; DROP TABLE scans");
  const json towers = body(client.Get("/api/v1/towers"));
  ASSERT_EQ(towers["towers"].size(), 1u);
  const std::string link = towers["towers"][0]["links"]["segments"];
  const json segments = body(client.Get(link));
  EXPECT_EQ(segments["tower"], "../../etc");
  ASSERT_EQ(segments["segments"].size(), 1u);
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().string().find("etc"), std::string::npos) << entry.path();
  }
  expectProblem(upload(client, "tower=%C3%28&segment=S&units=mm", "1 2 3\n", 400), 400);
}

TEST_P(ServiceTest, JobsPaginateCancelAndRetry) {
  // One worker and five scans: the last one is still queued when it is cancelled.
  const Pair& p = pair();
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  json last;
  for (const char* segment : {"A", "B", "C", "D", "E"}) {
    last = upload(client, std::string("tower=T&segment=") + segment + "&units=mm", p.lower_bytes);
  }
  // Pages by cursor: each links.next starts after the last job of its page.
  std::vector<std::int64_t> seen;
  std::string link = "/api/v1/jobs?limit=2";
  for (int page = 0; page < 3; ++page) {
    const json doc = body(client.Get(link));
    EXPECT_EQ(doc["total"], 5);
    for (const json& job : doc["jobs"]) seen.push_back(job["id"]);
    if (page < 2) {
      ASSERT_TRUE(doc["links"]["next"].is_string()) << doc.dump();
      EXPECT_EQ(doc["jobs"].size(), 2u);
      link = doc["links"]["next"];
      EXPECT_NE(link.find("limit=2"), std::string::npos) << link;
    } else {
      EXPECT_EQ(doc["jobs"].size(), 1u);
      EXPECT_TRUE(doc["links"]["next"].is_null());
    }
  }
  EXPECT_EQ(seen, (std::vector<std::int64_t>{1, 2, 3, 4, 5}));
  expectProblem(body(client.Get("/api/v1/jobs?state=bogus")), 400);
  expectProblem(body(client.Get("/api/v1/jobs?offset=2")), 400);

  const std::string job = "/api/v1/jobs/" + std::to_string(last["job_id"].get<int>());
  auto cancel = client.Delete(job);
  ASSERT_TRUE(cancel);
  // Queued: cancelled at once (200). Running: it stops at its next stage boundary (202).
  // Already finished on a fast machine: 409.
  ASSERT_TRUE(cancel->status == 200 || cancel->status == 202 || cancel->status == 409)
      << cancel->body;
  const json ended = waitForJob(client, last["job_id"], std::chrono::seconds(30));
  if (cancel->status == 200) {
    EXPECT_EQ(ended["state"], "cancelled");
    EXPECT_EQ(body(client.Delete(job))["status"], 409);
  }
  auto retry = client.Post(job + "/retry");
  ASSERT_TRUE(retry);
  if (ended["state"] == "succeeded") {
    EXPECT_EQ(retry->status, 409) << retry->body;
  } else {
    EXPECT_EQ(retry->status, 202) << retry->body;
    EXPECT_EQ(body(retry)["state"], "queued");
  }
}

TEST_P(ServiceTest, SigtermMidJobExitsCleanlyAndTheJobFinishesAfterRestart) {
  const Pair& p = pair();
  std::int64_t job_id = 0;
  {
    ServerProcess server(data, kToken, {"--workers", "1"});
    auto client = server.client();
    // Multipart, as `curl -F file=@upper.ply` sends it.
    const httplib::MultipartFormDataItems items = {
        {"file", p.upper_bytes, "upper.ply", "application/octet-stream"}};
    auto res = client.Post(scansUrl("tower=T&segment=A&units=mm"), items);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 202) << res->body;
    const json accepted = json::parse(res->body);
    EXPECT_EQ(accepted["format"], "ply");
    job_id = accepted["job_id"];
    EXPECT_EQ(body(client.Get(accepted["links"]["scan"].get<std::string>()))["original_name"],
              "upper.ply");
    pollJob(
        client, job_id, [](const json& j) { return j.value("state", "") != "queued"; },
        std::chrono::seconds(30));
    EXPECT_EQ(server.terminate(), 0) << server.log();
  }
  ServerProcess again(data, kToken, {"--workers", "1"});
  auto client = again.client();
  const json done = waitForJob(client, job_id);
  EXPECT_TRUE(done["state"] == "succeeded" || done["state"] == "failed") << done.dump();
}

TEST_P(ServiceTest, LimitsAnswer413And507AndReadinessFollowsTheDisk) {
  {
    ServerProcess server(data, kToken, {"--max-upload-bytes", "100"});
    auto client = server.client();
    const json big = upload(client, "tower=T&segment=S&units=mm", std::string(1000, '1'), 413);
    expectProblem(big, 413);
    auto ready = client.Get("/readyz");
    ASSERT_TRUE(ready);
    EXPECT_EQ(ready->status, 200);
  }
  // A threshold above any disk's free space stands in for a full disk.
  ServerProcess full(data, kToken, {"--min-free-bytes", "1000000000000000"});
  auto client = full.client();
  expectProblem(upload(client, "tower=T&segment=S&units=mm", "1 2 3\n", 507), 507);
  auto ready = full.anonymousClient().Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 503);
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
}

TEST_P(ServiceTest, KilledMidUploadLeavesNoPartialFileAndNoScan) {
  {
    ServerProcess server(data, kToken);
    std::atomic<bool> release{false};
    std::thread uploader([&] {
      auto client = server.client();
      client.set_write_timeout(5, 0);
      const std::string header =
          "ply\nformat ascii 1.0\nelement vertex 1000000\n"
          "property float x\nproperty float y\nproperty float z\nend_header\n";
      (void)client.Put(
          scansUrl("tower=T&segment=S&units=mm"), 100000000,
          [&](std::size_t offset, std::size_t, httplib::DataSink& sink) {
            if (offset == 0) return sink.write(header.data(), header.size());
            if (offset < 4000000) {
              const std::string lines(1 << 20, '1');
              return sink.write(lines.data(), lines.size());
            }
            while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(10));
            return false;
          },
          "application/octet-stream");
    });
    bool partial = false;
    for (int i = 0; i < 500 && !partial; ++i) {
      for (const auto& entry : std::filesystem::directory_iterator(data / "uploads")) {
        partial = partial || entry.file_size() > 1000000;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(partial) << "the upload never reached the disk";
    server.kill9();
    release = true;
    uploader.join();
  }
  ServerProcess again(data, kToken);
  auto client = again.client();
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 0);
  EXPECT_TRUE(body(client.Get("/api/v1/towers"))["towers"].empty());
}

TEST_P(ServiceTest, UploadsBeyondTheConcurrencyLimitAnswer503WithRetryAfter) {
  ServerProcess server(data, kToken, {"--max-concurrent-uploads", "1"});
  std::atomic<bool> release{false};
  std::thread slow([&] {
    auto client = server.client();
    (void)client.Put(
        scansUrl("tower=T&segment=S&units=mm"), 10000000,
        [&](std::size_t offset, std::size_t, httplib::DataSink& sink) {
          if (offset > 0) {
            while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(10));
            return false;
          }
          const std::string first(1 << 20, '1');
          return sink.write(first.data(), first.size());
        },
        "application/octet-stream");
  });
  bool streaming = false;
  for (int i = 0; i < 500 && !streaming; ++i) {
    streaming = !std::filesystem::is_empty(data / "uploads");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(streaming);
  auto client = server.client();
  auto busy = client.Put(scansUrl("tower=T&segment=S2&units=mm"), "1 2 3\n", "text/plain");
  release = true;
  slow.join();
  ASSERT_TRUE(busy);
  EXPECT_EQ(busy->status, 503);
  EXPECT_EQ(busy->get_header_value("Retry-After"), "5");
  EXPECT_TRUE(server.alive());
}

INSTANTIATE_TEST_SUITE_P(Backends, ServiceTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
