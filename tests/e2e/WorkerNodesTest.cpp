// Worker nodes end to end on the test PostgreSQL: API nodes (`serve --workers 0`) and
// `towerscan worker` processes sharing one data folder. A worker killed with -9 loses its
// job to another within its lease, and every job still succeeds exactly once; a cancel asked
// on an API node stops the job on the worker that runs it; two API nodes and three workers
// racing on the same uploads make no duplicate scan, job or check.

#include "tests/e2e/ServerProcess.h"
#include "tests/support/PostgresSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <set>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

const std::string kToken = "nodes-token-5c1e";
// Short leases keep the takeover (and the test) quick.
constexpr int kLeaseS = 3;

// `towerscan check --json` on the synthetic pair: the single-node report.
const json& cliReport() {
  static const json report = [] {
    const SynthPair& pair = synthPair();
    const TempDir dir;
    const auto out = dir / "check.json";
    const std::string command = towerscanBinary().string() + " check " + pair.upper.string() + " " +
                                pair.lower.string() + " --json > " + out.string() + " 2>/dev/null";
    (void)std::system(command.c_str());
    return json::parse(readFile(out), nullptr, false);
  }();
  return report;
}

// The pid in a lease's holder, "host:pid:random/attempt".
pid_t holderPid(const std::optional<std::string>& holder) {
  if (!holder) return -1;
  const auto first = holder->find(':');
  const auto second = holder->find(':', first + 1);
  if (first == std::string::npos || second == std::string::npos) return -1;
  return static_cast<pid_t>(std::stol(holder->substr(first + 1, second - first - 1)));
}

struct WorkerNodesTest : ::testing::Test {
  TempDir dir;
  std::filesystem::path data = dir / "var";
  TestDatabase database{storage::Backend::Postgres, data / "towerscan.db"};
  std::unique_ptr<storage::Store> records = database.openStore();

  void SetUp() override {
    ::setenv("TOWERSCAN_DATABASE_URL", database.url().c_str(), 1);
    ::setenv("TOWERSCAN_JOB_LEASE_S", std::to_string(kLeaseS).c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("TOWERSCAN_DATABASE_URL");
    ::unsetenv("TOWERSCAN_JOB_LEASE_S");
  }

  std::vector<std::unique_ptr<ServerProcess>> startWorkers(int count) {
    std::vector<std::unique_ptr<ServerProcess>> workers;
    for (int i = 0; i < count; ++i) {
      workers.push_back(std::make_unique<ServerProcess>(
          WorkerNode{}, data,
          std::vector<std::string>{"--workers", "1", "--threads-per-job", "1"}));
    }
    return workers;
  }

  std::vector<storage::JobRow> jobs() { return records->jobs(std::nullopt, 1000, 0); }

  // Polls the records until `done` holds for the jobs; returns them.
  template <typename Done>
  std::vector<storage::JobRow> waitForJobs(Done done, seconds timeout) {
    const auto deadline = Clock::now() + timeout;
    std::vector<storage::JobRow> rows = jobs();
    while (!done(rows) && Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      rows = jobs();
    }
    return rows;
  }

  std::vector<storage::JobRow> waitUntilEnded(std::size_t count) {
    return waitForJobs(
        [count](const std::vector<storage::JobRow>& rows) {
          return rows.size() == count && std::all_of(rows.begin(), rows.end(), [](const auto& r) {
                   return r.state != storage::JobState::Queued &&
                          r.state != storage::JobState::Running;
                 });
        },
        seconds(300));
  }

  std::vector<storage::CheckRow> waitForChecks(std::size_t count) {
    const auto deadline = Clock::now() + seconds(60);
    std::vector<storage::CheckRow> checks;
    do {
      checks = records->checksPage(storage::CheckFilter{}, 0, 1000);
      const bool settled =
          checks.size() >= count && std::none_of(checks.begin(), checks.end(), [](const auto& c) {
            return c.state == storage::CheckState::Pending;
          });
      if (settled) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } while (Clock::now() < deadline);
    return checks;
  }

  // A job a worker process has just taken (not past its read, so far from its end: a kill
  // now is mid-job), waiting for one.
  std::optional<storage::JobRow> jobJustTakenBy(pid_t pid) {
    const auto taken = [pid](const storage::JobRow& r) {
      return r.state == storage::JobState::Running && holderPid(r.lease_owner) == pid &&
             (r.stage == "queued" || r.stage == "read");
    };
    const auto rows = waitForJobs(
        [&](const std::vector<storage::JobRow>& all) {
          return std::any_of(all.begin(), all.end(), taken);
        },
        seconds(120));
    for (const auto& row : rows) {
      if (taken(row)) return row;
    }
    return std::nullopt;
  }
};

void expectSingleNodeReport(const storage::CheckRow& check) {
  ASSERT_EQ(check.state, storage::CheckState::Succeeded) << check.error.value_or("");
  const json report = json::parse(check.report_json.value_or("{}"));
  const json& reference = cliReport();
  ASSERT_EQ(report["pairs"].size(), 4U);
  ASSERT_EQ(reference["pairs"].size(), 4U) << "towerscan check gave no report";
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(report["pairs"][i]["corner"], reference["pairs"][i]["corner"]);
    EXPECT_NEAR(report["pairs"][i]["error_mm"].get<double>(),
                reference["pairs"][i]["error_mm"].get<double>(), 1e-3);
  }
  EXPECT_EQ(report["within_tolerance"], reference["within_tolerance"]);
}

TEST_F(WorkerNodesTest, AWorkerKilledMidJobLosesItAndEveryJobSucceedsOnce) {
  const SynthPair& pair = synthPair();
  ServerProcess api(data, kToken, {"--workers", "0"});
  auto workers = startWorkers(3);
  auto client = api.client();
  constexpr int kTowers = 10;  // 20 scans, 10 automatic checks
  for (int t = 0; t < kTowers; ++t) {
    const std::string tower = "tower=T" + std::to_string(t);
    (void)putScan(client, tower + "&segment=S13&order=13&units=mm", pair.upper_bytes);
    (void)putScan(client, tower + "&segment=S14&order=14&units=mm", pair.lower_bytes);
  }
  const auto victim = jobJustTakenBy(workers[0]->pid());
  ASSERT_TRUE(victim) << workers[0]->log();
  workers[0]->kill9();

  const auto ended = waitUntilEnded(2 * kTowers);
  ASSERT_EQ(ended.size(), 2U * kTowers);
  for (const auto& job : ended) {
    EXPECT_EQ(job.state, storage::JobState::Succeeded)
        << "job " << job.id << ": " << job.error.value_or("");
    // The killed worker's job ran twice (the second on another node); every other once.
    EXPECT_EQ(job.attempts, job.id == victim->id ? 2 : 1) << "job " << job.id;
  }
  const auto retaken = records->job(victim->id);
  EXPECT_NE(holderPid(retaken->lease_owner), holderPid(victim->lease_owner));
  const auto checks = waitForChecks(kTowers);
  ASSERT_EQ(checks.size(), static_cast<std::size_t>(kTowers));
  for (const auto& check : checks) expectSingleNodeReport(check);
  EXPECT_EQ(records->scansPage(storage::ScanFilter{}, 0, 1000).size(), 2U * kTowers);
}

TEST_F(WorkerNodesTest, AnIdleWorkerTakesOverWithinTheLeaseAndACancelReachesAnyNode) {
  // A scan whose job lasts seconds, so that it is still running when the cancel comes.
  const auto scan = dir / "large";
  const std::string synth = towerscanBinary().string() + " synth " + scan.string() +
                            " --points 3000000 --seed 2 >/dev/null 2>&1";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  ServerProcess api(data, kToken, {"--workers", "0"});
  auto workers = startWorkers(2);
  auto client = api.client();
  const std::int64_t job_id = putScan(client, "tower=T&segment=S13&order=13&units=mm",
                                      readFile(scan / "upper.ply"))["job_id"];
  auto held = waitForJobs(
      [](const auto& rows) {
        return rows.size() == 1 && rows[0].state == storage::JobState::Running;
      },
      seconds(60));
  ASSERT_EQ(held.size(), 1U);
  const pid_t holder = holderPid(held[0].lease_owner);
  auto& victim = workers[0]->pid() == holder ? workers[0] : workers[1];
  auto& survivor = workers[0]->pid() == holder ? workers[1] : workers[0];
  victim->kill9();
  const auto killed_at = Clock::now();
  const auto taken = waitForJobs(
      [](const auto& rows) { return rows.size() == 1 && rows[0].attempts == 2; }, seconds(60));
  const auto takeover = Clock::now() - killed_at;
  ASSERT_EQ(taken[0].attempts, 2) << survivor->log();
  EXPECT_EQ(holderPid(taken[0].lease_owner), survivor->pid());
  // The lease lapses at most kLeaseS after the kill; the idle worker wakes for it.
  EXPECT_LE(takeover, seconds(kLeaseS + 4));

  // The cancel, asked on the API node, reaches the worker through the database.
  auto cancel = client.Delete("/api/v1/jobs/" + std::to_string(job_id));
  ASSERT_TRUE(cancel);
  if (cancel->status == 202) {
    const auto cancelled =
        waitForJobs([](const auto& rows) { return rows[0].state == storage::JobState::Cancelled; },
                    seconds(20));
    EXPECT_EQ(cancelled[0].state, storage::JobState::Cancelled) << survivor->log();
    // The worker writes the end state first, then logs it.
    const std::string said = "job " + std::to_string(job_id) + " cancelled";
    const auto deadline = Clock::now() + seconds(5);
    while (survivor->log().find(said) == std::string::npos && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_NE(survivor->log().find(said), std::string::npos) << survivor->log();
  } else {
    FAIL() << "the job was not running when cancelled: " << cancel->status << " " << cancel->body;
  }
}

TEST_F(WorkerNodesTest, TwoApiNodesAndThreeWorkersMakeNoDuplicateScanJobOrCheck) {
  const SynthPair& pair = synthPair();
  ServerProcess api_a(data, kToken, {"--workers", "0"});
  ServerProcess api_b(data, kToken, {"--workers", "0"});
  auto workers = startWorkers(3);
  constexpr int kTowers = 3;
  std::set<std::int64_t> scan_ids;
  for (int t = 0; t < kTowers; ++t) {
    for (const int order : {13, 14}) {
      const std::string query = "tower=T" + std::to_string(t) + "&segment=S" +
                                std::to_string(order) + "&order=" + std::to_string(order) +
                                "&units=mm";
      const httplib::Headers key = {
          {"Idempotency-Key", "race-" + std::to_string(t) + "-" + std::to_string(order)}};
      const std::string& bytes = order == 13 ? pair.upper_bytes : pair.lower_bytes;
      // The same upload sent to both API nodes at once, as a client retrying elsewhere.
      json answers[2];
      std::thread other([&] {
        auto client = api_b.client();
        answers[1] =
            body(client.Put("/api/v1/scans?" + query, key, bytes, "application/octet-stream"));
      });
      auto client = api_a.client();
      answers[0] =
          body(client.Put("/api/v1/scans?" + query, key, bytes, "application/octet-stream"));
      other.join();
      ASSERT_TRUE(answers[0].contains("scan_id")) << answers[0].dump();
      EXPECT_EQ(answers[0]["scan_id"], answers[1]["scan_id"]);
      EXPECT_EQ(answers[0]["job_id"], answers[1]["job_id"]);
      scan_ids.insert(answers[0]["scan_id"].get<std::int64_t>());
    }
  }
  EXPECT_EQ(scan_ids.size(), 2U * kTowers);
  const auto ended = waitUntilEnded(2 * kTowers);
  ASSERT_EQ(ended.size(), 2U * kTowers);
  for (const auto& job : ended) EXPECT_EQ(job.state, storage::JobState::Succeeded);
  EXPECT_EQ(records->scansPage(storage::ScanFilter{}, 0, 1000).size(), 2U * kTowers);
  const auto checks = waitForChecks(kTowers);
  // Let any late duplicate appear before counting.
  std::this_thread::sleep_for(seconds(1));
  const auto settled = records->checksPage(storage::CheckFilter{}, 0, 1000);
  ASSERT_EQ(settled.size(), static_cast<std::size_t>(kTowers));
  std::set<std::pair<std::int64_t, std::int64_t>> pairs;
  for (const auto& check : settled) {
    pairs.insert({check.upper_scan, check.lower_scan});
    expectSingleNodeReport(check);
  }
  EXPECT_EQ(pairs.size(), static_cast<std::size_t>(kTowers));
}

// With SQLite the records are one server's file: a worker node is refused, saying why.
TEST(WorkerNodeOnSqlite, IsRefusedNamingTheReason) {
  const TempDir dir;
  const auto err = dir / "worker.err";
  const std::string command = "env -u TOWERSCAN_DATABASE_URL " + towerscanBinary().string() +
                              " worker --data-dir " + (dir / "var").string() + " 2>" + err.string();
  EXPECT_EQ(WEXITSTATUS(std::system(command.c_str())), 2);
  const std::string message = readFile(err);
  EXPECT_NE(message.find("needs --database postgresql://"), std::string::npos) << message;
  EXPECT_NE(message.find("serve --workers N"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(dir / "var")) << "the folder was touched";
}

}  // namespace
}  // namespace towerscan::testing
