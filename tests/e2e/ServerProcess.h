#pragma once
/// The real `towerscan serve` as a child process on a free port, for end-to-end tests.

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <sys/types.h>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace towerscan::testing {

class ServerProcess {
 public:
  /// Starts `towerscan serve --port 0 --data-dir DIR --token TOKEN ARGS…` and waits for its
  /// "listening on" line. Output goes to DIR/../serve-N.{out,err}.
  ServerProcess(const std::filesystem::path& data_dir, std::string token,
                std::vector<std::string> extra_args = {});
  /// SIGTERM, then SIGKILL if it has not exited after 20 s.
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  [[nodiscard]] int port() const { return port_; }
  /// A client that sends the bearer token (when there is one).
  [[nodiscard]] httplib::Client client() const;
  /// A client without any token.
  [[nodiscard]] httplib::Client anonymousClient() const;
  /// SIGTERM and wait; returns the exit status (-1 if it did not exit normally).
  int terminate();
  /// SIGKILL and wait: a crash at this very moment.
  void kill9();
  [[nodiscard]] bool alive() const;
  [[nodiscard]] std::string log() const;

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string token_;
  std::filesystem::path out_;
  std::filesystem::path err_;
};

/// The JSON body of a response (fails the test on a transport error or invalid JSON).
[[nodiscard]] nlohmann::json body(const httplib::Result& result);

/// Polls GET /api/v1/jobs/{id} until the job is succeeded, failed or cancelled.
[[nodiscard]] nlohmann::json waitForJob(httplib::Client& client, std::int64_t job_id,
                                        std::chrono::seconds timeout = std::chrono::seconds(90));

/// Polls until the predicate holds for the job's document (or the timeout passes).
template <typename Predicate>
nlohmann::json pollJob(httplib::Client& client, std::int64_t job_id, Predicate done,
                       std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  nlohmann::json job;
  while (std::chrono::steady_clock::now() < deadline) {
    auto res = client.Get("/api/v1/jobs/" + std::to_string(job_id));
    if (res && res->status == 200) {
      job = nlohmann::json::parse(res->body);
      if (done(job)) return job;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return job;
}

}  // namespace towerscan::testing
