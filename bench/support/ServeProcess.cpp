#include "bench/support/ServeProcess.h"

#include <fcntl.h>
#include <spawn.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace towerscan::bench {

ServeProcess startServe(const std::string& binary, const std::filesystem::path& dir,
                        const std::vector<std::string>& extra_args) {
  std::vector<std::string> args = {binary, "serve",      "--port",
                                   "0",    "--data-dir", (dir / "var").string()};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const auto out = dir / "serve.out";
  const auto err = dir / "serve.err";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ServeProcess server;
  const int spawned = posix_spawn(&server.pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw std::runtime_error("cannot start " + binary);
  const std::string marker = "listening on http://127.0.0.1:";
  for (int i = 0; i < 1500; ++i) {
    const std::string text = slurp(out);
    if (const auto at = text.find(marker); at != std::string::npos) {
      server.port = std::stoi(text.substr(at + marker.size()));
      return server;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  throw std::runtime_error("server printed no port (see " + err.string() + ")");
}

long rssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace towerscan::bench
