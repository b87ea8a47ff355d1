// Each analysis of `towerscan serve` runs in a child process (`towerscan run-job`): the
// child's death fails its job and not the server, it dies with the server, and it stops
// at a stage boundary on shutdown and cancel. The child is found through /proc.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "child-token-9d41";

// A 2M-point synthetic scan: its job lasts long enough to be caught running.
const std::string& scanBytes() {
  static const std::unique_ptr<std::string> bytes = [] {
    static TempDir dir;
    const std::string synth = towerscanBinary().string() + " synth " + (dir / "s").string() +
                              " --points 2000000 --seed 3 >/dev/null 2>/dev/null";
    if (std::system(synth.c_str()) != 0) throw std::runtime_error("synth failed");
    return std::make_unique<std::string>(readFile(dir / "s" / "upper.ply"));
  }();
  return *bytes;
}

// /proc/PID/stat after the command's closing parenthesis: state, ppid, … (fields 3…).
std::vector<std::string> statFields(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return {};
  std::istringstream rest(text.substr(close + 1));
  std::vector<std::string> fields;
  for (std::string field; rest >> field;) fields.push_back(field);
  return fields;
}

bool isRunJob(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline");
  std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return cmdline.find(std::string("run-job") + '\0') != std::string::npos;
}

// The server's `run-job` child, polled for every 2 ms until `timeout`.
std::optional<pid_t> findChild(pid_t server, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
      const std::string name = entry.path().filename().string();
      if (name.find_first_not_of("0123456789") != std::string::npos) continue;
      const auto pid = static_cast<pid_t>(std::stol(name));
      const auto fields = statFields(pid);
      if (fields.size() > 1 && fields[1] == std::to_string(server) && isRunJob(pid)) return pid;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return std::nullopt;
}

// Gone, or a zombie waiting for init.
bool deadWithin(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto fields = statFields(pid);
    if (fields.empty() || fields[0] == "Z" || fields[0] == "X") return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

std::int64_t uploadScan(httplib::Client& client, const std::string& segment) {
  auto res = client.Put("/api/v1/scans?tower=T&segment=" + segment + "&units=mm", scanBytes(),
                        "application/octet-stream");
  EXPECT_TRUE(res);
  if (!res) return 0;
  EXPECT_EQ(res->status, 202) << res->body;
  return json::parse(res->body).value("job_id", std::int64_t{0});
}

struct JobProcessTest : BackendTest {};

TEST_P(JobProcessTest, AKilledAnalysisProcessFailsItsJobAndTheServerGoesOn) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  std::int64_t job = uploadScan(client, "A");
  const auto child = findChild(server.pid(), std::chrono::seconds(30));
  ASSERT_TRUE(child) << server.log();

  // At nice 10, in a session of its own, holding none of the server's sockets (its stdin,
  // fd 0, is the socket its job ids come on).
  const auto fields = statFields(*child);
  ASSERT_GT(fields.size(), 16u);
  EXPECT_EQ(fields[16], "10") << "nice of the analysis process";
  EXPECT_EQ(fields[3], std::to_string(*child)) << "a session of its own";
  for (const auto& fd : std::filesystem::directory_iterator(
           "/proc/" + std::to_string(*child) + "/fd",
           std::filesystem::directory_options::skip_permission_denied)) {
    std::error_code ec;
    const auto target = std::filesystem::read_symlink(fd.path(), ec).string();
    if (fd.path().filename() == "0") continue;
    EXPECT_EQ(target.find("socket:"), std::string::npos) << fd.path() << " → " << target;
  }

  // What the OOM killer would do, while the job reads its scan: well inside the job (a
  // process killed before it took its job is replaced and the job runs). A poll that misses
  // the read stage tries again with the next scan.
  bool killed = false;
  for (int round = 0; round < 5 && !killed; ++round) {
    if (round > 0) job = uploadScan(client, std::to_string(round));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      const json seen = body(client.Get("/api/v1/jobs/" + std::to_string(job)));
      if (seen.value("state", "") == "running" && seen.value("stage", "") == "read") {
        ASSERT_EQ(::kill(*child, SIGKILL), 0);
        killed = true;
        break;
      }
      if (seen.value("state", "") != "queued" && seen.value("state", "") != "running") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ASSERT_TRUE(killed) << server.log();
  const json failed = waitForJob(client, job, std::chrono::seconds(30));
  ASSERT_EQ(failed["state"], "failed") << failed.dump() << server.log();
  EXPECT_NE(failed.value("error", "").find("analysis process killed by signal 9"),
            std::string::npos)
      << failed.dump();
  EXPECT_TRUE(server.alive());
  auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);

  const json next = waitForJob(client, uploadScan(client, "B"));
  EXPECT_EQ(next["state"], "succeeded") << next.dump() << server.log();
  EXPECT_NE(server.log().find("job " + std::to_string(job) + " failed: analysis process killed"),
            std::string::npos)
      << server.log();
  EXPECT_EQ(server.terminate(), 0) << server.log();
}

TEST_P(JobProcessTest, TheAnalysisProcessDiesWithAKilledServer) {
  std::int64_t job = 0;
  {
    ServerProcess server(data, kToken, {"--workers", "1"});
    auto client = server.client();
    job = uploadScan(client, "A");
    const auto child = findChild(server.pid(), std::chrono::seconds(30));
    ASSERT_TRUE(child) << server.log();
    server.kill9();
    EXPECT_TRUE(deadWithin(*child, std::chrono::seconds(5)));
  }
  // Nothing lost: the restarted server runs the job again.
  ServerProcess again(data, kToken, {"--workers", "1"});
  auto client = again.client();
  const json done = waitForJob(client, job);
  EXPECT_EQ(done["state"], "succeeded") << done.dump() << again.log();
  EXPECT_EQ(done["attempts"], 2);
}

TEST_P(JobProcessTest, SigtermStopsTheAnalysisProcessAndRequeuesItsJob) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const std::int64_t job = uploadScan(client, "A");
  const auto child = findChild(server.pid(), std::chrono::seconds(30));
  ASSERT_TRUE(child) << server.log();
  EXPECT_EQ(server.terminate(), 0) << server.log();
  EXPECT_TRUE(deadWithin(*child, std::chrono::seconds(1)));
  // Unless it finished first, the job is back in the queue, not failed.
  const auto states = database.column("SELECT state FROM jobs WHERE id = " + std::to_string(job));
  const std::string state = states.empty() ? "" : states.front();
  EXPECT_TRUE(state == "queued" || state == "succeeded") << state << "\n" << server.log();
  if (state == "queued") {
    EXPECT_NE(server.log().find("job " + std::to_string(job) + " re-queued at shutdown"),
              std::string::npos)
        << server.log();
  }
}

TEST_P(JobProcessTest, CancelStopsTheAnalysisProcessAtItsNextBoundary) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const std::int64_t job = uploadScan(client, "A");
  ASSERT_TRUE(findChild(server.pid(), std::chrono::seconds(30))) << server.log();
  auto cancel = client.Delete("/api/v1/jobs/" + std::to_string(job));
  ASSERT_TRUE(cancel);
  ASSERT_TRUE(cancel->status == 202 || cancel->status == 409) << cancel->body;
  const json ended = waitForJob(client, job, std::chrono::seconds(30));
  if (cancel->status == 202) {
    EXPECT_EQ(ended["state"], "cancelled") << ended.dump();
  }
  EXPECT_EQ(server.terminate(), 0) << server.log();
}

// Waits until the job is running its analysis (past the claim), so that a signal to the
// child lands inside the job.
void waitUntilRunning(httplib::Client& client, std::int64_t job) {
  (void)pollJob(
      client, job, [](const json& seen) { return seen.value("state", "") == "running"; },
      std::chrono::seconds(30));
}

TEST_P(JobProcessTest, AStoppedAnalysisProcessIsKilledByTheWatchdogAndItsJobFails) {
  ServerProcess server(data, kToken, {"--workers", "1", "--job-heartbeat-timeout-s", "3"});
  auto client = server.client();
  const std::int64_t job = uploadScan(client, "A");
  const auto child = findChild(server.pid(), std::chrono::seconds(30));
  ASSERT_TRUE(child) << server.log();
  waitUntilRunning(client, job);
  ASSERT_EQ(::kill(*child, SIGSTOP), 0);
  const auto stopped = std::chrono::steady_clock::now();
  const json failed = waitForJob(client, job, std::chrono::seconds(30));
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - stopped).count();
  ASSERT_EQ(failed["state"], "failed") << failed.dump() << server.log();
  EXPECT_NE(failed.value("error", "").find("sent no heartbeat for 3 s"), std::string::npos)
      << failed.dump();
  EXPECT_GE(waited, 2.5);
  EXPECT_TRUE(deadWithin(*child, std::chrono::seconds(5)));
  // The worker is free again: the next job gets a new analysis process.
  const json next = waitForJob(client, uploadScan(client, "B"));
  EXPECT_EQ(next["state"], "succeeded") << next.dump() << server.log();
}

TEST_P(JobProcessTest, ACancelKillsAnAnalysisProcessThatReachesNoBoundary) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const std::int64_t job = uploadScan(client, "A");
  const auto child = findChild(server.pid(), std::chrono::seconds(30));
  ASSERT_TRUE(child) << server.log();
  waitUntilRunning(client, job);
  // Stopped, it reaches no stage boundary and sends no heartbeat (the watchdog's 60 s are
  // far off): only the cancel can end it.
  ASSERT_EQ(::kill(*child, SIGSTOP), 0);
  auto cancel = client.Delete("/api/v1/jobs/" + std::to_string(job));
  ASSERT_TRUE(cancel);
  ASSERT_EQ(cancel->status, 202) << cancel->body;
  const json ended = waitForJob(client, job, std::chrono::seconds(10));
  EXPECT_EQ(ended["state"], "cancelled") << ended.dump() << server.log();
  EXPECT_TRUE(deadWithin(*child, std::chrono::seconds(5)));
  EXPECT_EQ(server.terminate(), 0) << server.log();
}

INSTANTIATE_TEST_SUITE_P(Backends, JobProcessTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
