#include "tests/e2e/ServerProcess.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace towerscan::testing {
namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every response a client of ours receives, one JSON line each in
// TOWERSCAN_RESPONSE_LOG_DIR/<pid>.jsonl, for ctest openapi_responses to validate against
// openapi.yaml (tests/openapi/validate_responses.mjs).
void recordResponse(const httplib::Request& req, const httplib::Response& res) {
  static std::mutex mutex;
  const std::lock_guard lock(mutex);
  const std::filesystem::path dir = TOWERSCAN_RESPONSE_LOG_DIR;
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  nlohmann::json headers = nlohmann::json::object();
  for (const auto& [name, value] : res.headers) {
    std::string key = name;
    std::transform(key.begin(), key.end(), key.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    headers[key] = value;
  }
  const nlohmann::json line = {{"method", req.method},
                               {"target", req.path},
                               {"status", res.status},
                               {"headers", headers},
                               {"body", res.body}};
  std::ofstream out(dir / (std::to_string(::getpid()) + ".jsonl"), std::ios::app);
  out << line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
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
  std::vector<std::string> args = {towerscanBinary().string(), "serve", "--data-dir",
                                   data_dir.string()};
  if (std::find(extra_args.begin(), extra_args.end(), "--port") == extra_args.end()) {
    args.insert(args.end(), {"--port", "0"});
  }
  if (!token_.empty()) {
    args.push_back("--token");
    args.push_back(token_);
  }
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  port_ = std::stoi(launch(data_dir, args, "listening on http://127.0.0.1:"));
}

ServerProcess::ServerProcess(WorkerNode /*worker*/, const std::filesystem::path& data_dir,
                             std::vector<std::string> extra_args) {
  std::vector<std::string> args = {towerscanBinary().string(), "worker", "--data-dir",
                                   data_dir.string()};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  (void)launch(data_dir, args, "towerscan: worker node running ");
}

std::string ServerProcess::launch(const std::filesystem::path& data_dir,
                                  std::vector<std::string> args, const std::string& marker) {
  static std::atomic<int> counter{0};
  const std::string stem =
      args[1] + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  out_ = data_dir.parent_path() / (stem + ".out");
  err_ = data_dir.parent_path() / (stem + ".err");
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

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string out = slurp(out_);
    if (const auto at = out.find(marker);
        at != std::string::npos && out.find('\n', at) != std::string::npos) {
      return out.substr(at + marker.size());
    }
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("towerscan " + args[1] + " exited at start: " + slurp(err_));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill9();
  throw std::runtime_error("towerscan " + args[1] + " did not start: " + slurp(err_));
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) terminate();
}

httplib::Client ServerProcess::client() const {
  httplib::Client c("127.0.0.1", port_);
  if (!token_.empty()) c.set_default_headers({{"Authorization", "Bearer " + token_}});
  c.set_read_timeout(60, 0);
  c.set_write_timeout(60, 0);
  c.set_logger(recordResponse);
  return c;
}

httplib::Client ServerProcess::anonymousClient() const {
  httplib::Client c("127.0.0.1", port_);
  c.set_read_timeout(60, 0);
  c.set_logger(recordResponse);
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

RawConnection::RawConnection(int port) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error("socket() failed");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd_);
    throw std::runtime_error("cannot connect to port " + std::to_string(port));
  }
}

RawConnection::~RawConnection() {
  ::close(fd_);
}

bool RawConnection::send(const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

namespace {

// How many whole responses `text` holds (a response without Content-Length has no body).
int completeResponses(const std::string& text) {
  int count = 0;
  std::size_t at = 0;
  while (true) {
    const auto end = text.find("\r\n\r\n", at);
    if (end == std::string::npos) return count;
    std::size_t length = 0;
    std::string head = text.substr(at, end - at);
    std::transform(head.begin(), head.end(), head.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (const auto field = head.find("\r\ncontent-length:"); field != std::string::npos) {
      length = std::stoul(head.substr(field + 17));
    }
    if (text.size() < end + 4 + length) return count;
    ++count;
    at = end + 4 + length;
  }
}

}  // namespace

std::string RawConnection::receive(std::chrono::milliseconds timeout, int responses) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::string text;
  char buffer[65536];
  while (completeResponses(text) < responses) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

namespace {

// Logs a raw exchange as recordResponse does: the request line's method and target, the
// response's status, headers and body. Nothing when either line does not parse.
void recordRaw(const std::string& request, const std::string& response) {
  httplib::Request req;
  httplib::Response res;
  const std::size_t space = request.find(' ');
  const std::size_t end = request.find(' ', space + 1);
  res.status = rawStatus(response);
  const std::size_t head_end = response.find("\r\n\r\n");
  if (space == std::string::npos || end == std::string::npos || res.status == 0 ||
      head_end == std::string::npos) {
    return;
  }
  req.method = request.substr(0, space);
  req.path = request.substr(space + 1, end - space - 1);
  std::size_t at = response.find("\r\n") + 2;
  while (at < head_end) {
    const std::size_t line_end = response.find("\r\n", at);
    const std::string line = response.substr(at, line_end - at);
    if (const std::size_t colon = line.find(':'); colon != std::string::npos) {
      const std::size_t value = line.find_first_not_of(' ', colon + 1);
      res.headers.emplace(line.substr(0, colon),
                          value == std::string::npos ? std::string() : line.substr(value));
    }
    at = line_end + 2;
  }
  // A chunked body is left unread, as a streaming client's is.
  if (req.method != "HEAD" && res.has_header("Content-Length")) {
    res.body = response.substr(head_end + 4, res.get_header_value<std::size_t>("Content-Length"));
  }
  recordResponse(req, res);
}

}  // namespace

std::string rawRequest(int port, const std::string& request, std::chrono::milliseconds timeout) {
  RawConnection connection(port);
  connection.send(request);
  std::string response = connection.receive(timeout);
  recordRaw(request, response);
  return response;
}

int rawStatus(const std::string& response) {
  if (response.rfind("HTTP/1.", 0) != 0 || response.size() < 12) return 0;
  try {
    return std::stoi(response.substr(9, 3));
  } catch (const std::exception&) {
    return 0;
  }
}

const SynthPair& synthPair() {
  static const SynthPair made = [] {
    static const TempDir dir;
    const auto out = dir / "pair";
    const std::string synth = towerscanBinary().string() + " synth " + out.string() +
                              " --points 200000 --seed 1 2>/dev/null >/dev/null";
    if (std::system(synth.c_str()) != 0) throw std::runtime_error("synth failed");
    return SynthPair{out / "upper.ply", out / "lower.ply", readFile(out / "upper.ply"),
                     readFile(out / "lower.ply")};
  }();
  return made;
}

std::string designX(const nlohmann::json& v) {
  return std::to_string(v[0].get<double>()) + "," + std::to_string(v[1].get<double>()) + "," +
         std::to_string(v[2].get<double>());
}

nlohmann::json putScan(httplib::Client& client, const std::string& query,
                       const std::string& bytes) {
  auto res = client.Put("/api/v1/scans?" + query, bytes, "application/octet-stream");
  EXPECT_TRUE(res && res->status == 202) << (res ? res->body : "no answer");
  return res ? nlohmann::json::parse(res->body) : nlohmann::json();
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
