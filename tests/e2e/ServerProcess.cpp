#include "tests/e2e/ServerProcess.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <atomic>
#include <csignal>
#include <fstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace towerscan::testing {
namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int waitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return -1;
}

}  // namespace

ServerProcess::ServerProcess(const std::filesystem::path& data_dir, std::string token,
                             std::vector<std::string> extra_args)
    : token_(std::move(token)) {
  static std::atomic<int> counter{0};
  const std::string stem = "serve-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  out_ = data_dir.parent_path() / (stem + ".out");
  err_ = data_dir.parent_path() / (stem + ".err");
  std::vector<std::string> args = {towerscanBinary().string(), "serve", "--port", "0", "--data-dir",
                                   data_dir.string()};
  if (!token_.empty()) {
    args.push_back("--token");
    args.push_back(token_);
  }
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0]);

  const std::string marker = "listening on http://127.0.0.1:";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string out = slurp(out_);
    if (const auto at = out.find(marker);
        at != std::string::npos && out.find('\n', at) != std::string::npos) {
      port_ = std::stoi(out.substr(at + marker.size()));
      return;
    }
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("towerscan serve exited at start: " + slurp(err_));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill9();
  throw std::runtime_error("towerscan serve printed no port: " + slurp(err_));
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) terminate();
}

httplib::Client ServerProcess::client() const {
  httplib::Client c("127.0.0.1", port_);
  if (!token_.empty()) c.set_default_headers({{"Authorization", "Bearer " + token_}});
  c.set_read_timeout(60, 0);
  c.set_write_timeout(60, 0);
  return c;
}

httplib::Client ServerProcess::anonymousClient() const {
  httplib::Client c("127.0.0.1", port_);
  c.set_read_timeout(60, 0);
  return c;
}

int ServerProcess::terminate() {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  const int status = waitExit(pid_, std::chrono::seconds(20));
  pid_ = -1;
  return status;
}

void ServerProcess::kill9() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

bool ServerProcess::alive() const {
  if (pid_ <= 0) return false;
  int status = 0;
  return ::waitpid(pid_, &status, WNOHANG) == 0;
}

std::string ServerProcess::log() const {
  return slurp(err_);
}

nlohmann::json body(const httplib::Result& result) {
  if (!result) {
    ADD_FAILURE() << "request failed: " << httplib::to_string(result.error());
    return nullptr;
  }
  try {
    return nlohmann::json::parse(result->body);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << "not JSON (" << e.what() << "): " << result->body;
    return nullptr;
  }
}

nlohmann::json waitForJob(httplib::Client& client, std::int64_t job_id,
                          std::chrono::seconds timeout) {
  return pollJob(
      client, job_id,
      [](const nlohmann::json& job) {
        const std::string state = job.value("state", "");
        return state == "succeeded" || state == "failed" || state == "cancelled";
      },
      timeout);
}

}  // namespace towerscan::testing
