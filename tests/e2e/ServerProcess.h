#pragma once
/// The real `towerscan serve` as a child process on a free port (or a `towerscan worker`),
/// for end-to-end tests.

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <sys/types.h>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace towerscan::testing {

/// Selects ServerProcess's worker-node constructor.
struct WorkerNode {};

class ServerProcess {
 public:
  /// Starts `towerscan serve --port 0 --data-dir DIR --token TOKEN ARGS…` (no --port 0 when
  /// ARGS has a --port) and waits for its "listening on" line; an empty TOKEN passes none.
  /// Output goes to DIR/../serve-N.{out,err}. Throws std::runtime_error, with the server's
  /// stderr, when it exits at start.
  ServerProcess(const std::filesystem::path& data_dir, std::string token,
                std::vector<std::string> extra_args = {});
  /// Starts `towerscan worker --data-dir DIR ARGS…` (no HTTP: port() is 0) and waits for its
  /// "worker node running" line; output goes to DIR/../worker-N.{out,err}.
  ServerProcess(WorkerNode worker, const std::filesystem::path& data_dir,
                std::vector<std::string> extra_args = {});
  /// SIGTERM, then SIGKILL if it has not exited after 20 s.
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] pid_t pid() const { return pid_; }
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
  /// Spawns `args` and waits for `marker` on its stdout; returns what follows it.
  std::string launch(const std::filesystem::path& data_dir, std::vector<std::string> args,
                     const std::string& marker);

  pid_t pid_ = -1;
  int port_ = 0;
  std::string token_;
  std::filesystem::path out_;
  std::filesystem::path err_;
};

/// A raw TCP connection to 127.0.0.1, for requests httplib's client would correct.
class RawConnection {
 public:
  /// Connects; throws std::runtime_error when it cannot.
  explicit RawConnection(int port);
  ~RawConnection();
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  /// Sends all of `bytes`; false once the peer has closed or reset the connection.
  bool send(const std::string& bytes);
  /// Reads until the server closes the connection, `responses` whole responses (headers
  /// and Content-Length body) have arrived, or `timeout` passes.
  [[nodiscard]] std::string receive(std::chrono::milliseconds timeout, int responses = 1);

 private:
  int fd_ = -1;
};

/// Sends `request` on a new connection and returns the first response (see RawConnection).
[[nodiscard]] std::string rawRequest(int port, const std::string& request,
                                     std::chrono::milliseconds timeout = std::chrono::seconds(10));

/// The status of a raw response ("HTTP/1.1 404 Not Found…" gives 404); 0 without one.
[[nodiscard]] int rawStatus(const std::string& response);

/// The synthetic pair of `towerscan synth --points 200000 --seed 1`, made once per process:
/// its files and their bytes.
struct SynthPair {
  std::filesystem::path upper;
  std::filesystem::path lower;
  std::string upper_bytes;
  std::string lower_bytes;
};
[[nodiscard]] const SynthPair& synthPair();

/// A design x direction [x, y, z] (a synth-tower truth's) as the design_x parameter, "x,y,z".
[[nodiscard]] std::string designX(const nlohmann::json& v);

/// PUT /api/v1/scans?QUERY with `bytes`; expects a 202 and returns its body.
nlohmann::json putScan(httplib::Client& client, const std::string& query, const std::string& bytes);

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
