// Service figures for docs/PERFORMANCE.md "## Service": upload throughput over loopback,
// server RSS growth during a large upload, and status-poll latency with 50 concurrent
// pollers while a job runs. Traffic goes to 127.0.0.1 only, bounded in count and time.
//
//   build/bench/service_bench build/towerscan [--upload-mb 500] [--pollers 50] [--poll-s 5]

#include "bench/support/ServeProcess.h"
#include "engine/core/Statistics.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
namespace bench = towerscan::bench;
using bench::rssKb;
using bench::slurp;
using bench::startServe;
using towerscan::engine::quantile;

// A binary PLY whose header declares `points` float xyz vertices, streamed in 1 MiB chunks.
std::string plyHeader(std::uint64_t points) {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(points) +
         "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: service_bench TOWERSCAN_BINARY [--upload-mb 500] [--pollers 50] [--poll-s "
                 "5] [--job-points 5000000]\n";
    return 2;
  }
  const std::string binary = argv[1];
  std::uint64_t upload_mb = 500;
  int pollers = 50;
  int poll_s = 5;
  // Large enough that the analysis outlasts the polling (a 1M-point job takes under a second).
  std::uint64_t job_points = 5000000;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--upload-mb") upload_mb = std::stoull(argv[i + 1]);
    if (flag == "--pollers") pollers = std::stoi(argv[i + 1]);
    if (flag == "--poll-s") poll_s = std::stoi(argv[i + 1]);
    if (flag == "--job-points") job_points = std::stoull(argv[i + 1]);
  }
  const fs::path dir =
      fs::temp_directory_path() / ("towerscan-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::signal(SIGPIPE, SIG_IGN);
  const bench::ServeProcess server = startServe(binary, dir, {"--workers", "1"});
  httplib::Client client("127.0.0.1", server.port);
  client.set_read_timeout(300, 0);
  client.set_write_timeout(300, 0);

  // 1. Upload throughput and RSS growth.
  const std::uint64_t points = upload_mb * 1000000 / 12;
  const std::string header = plyHeader(points);
  const std::uint64_t total = header.size() + points * 12;
  std::string chunk(1 << 20, '\0');
  for (std::size_t i = 0; i < chunk.size(); ++i)
    chunk[i] = static_cast<char>((i * 2654435761u) >> 24);
  const long rss_before = rssKb(server.pid);
  std::atomic<long> rss_peak{rss_before};
  std::atomic<bool> uploading{true};
  std::thread sampler([&] {
    while (uploading) {
      rss_peak = std::max(rss_peak.load(), rssKb(server.pid));
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  const auto t0 = Clock::now();
  auto res = client.Put(
      "/api/v1/scans?tower=bench&segment=big&units=mm", total,
      [&](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        if (offset < header.size()) {
          sink.write(header.data() + offset, header.size() - offset);
          return true;
        }
        sink.write(chunk.data(), std::min<std::size_t>(length, chunk.size()));
        return true;
      },
      "application/octet-stream");
  const double upload_s = std::chrono::duration<double>(Clock::now() - t0).count();
  uploading = false;
  sampler.join();
  if (!res || res->status != 202) {
    std::cerr << "upload failed: " << (res ? res->body : httplib::to_string(res.error())) << "\n";
    ::kill(server.pid, SIGKILL);
    return 1;
  }
  const auto big_job = nlohmann::json::parse(res->body)["job_id"].get<long>();
  client.Delete("/api/v1/jobs/" + std::to_string(big_job));
  std::printf("upload: %.0f MB in %.2f s = %.0f MB/s over loopback\n",
              static_cast<double>(total) / 1e6, upload_s,
              static_cast<double>(total) / 1e6 / upload_s);
  std::printf("server RSS: %.1f MB before, %.1f MB peak during the upload: +%.1f MB\n",
              static_cast<double>(rss_before) / 1024.0,
              static_cast<double>(rss_peak.load()) / 1024.0,
              static_cast<double>(rss_peak.load() - rss_before) / 1024.0);

  // 2. Status polls while a job runs: a synthetic segment of job_points points.
  const auto synth = dir / "synth";
  const std::string cmd = binary + " synth " + synth.string() + " --points " +
                          std::to_string(job_points) + " --seed 5 >/dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    std::cerr << "synth failed\n";
    return 1;
  }
  // The cancelled big job may still be reading its file; wait until the worker is free.
  for (int i = 0; i < 600; ++i) {
    auto j = client.Get("/api/v1/jobs/" + std::to_string(big_job));
    if (j && nlohmann::json::parse(j->body)["state"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::ifstream scan(synth / "upper.ply", std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(scan), std::istreambuf_iterator<char>()};
  auto job_res = client.Put("/api/v1/scans?tower=bench&segment=poll&units=mm", bytes,
                            "application/octet-stream");
  const auto job = nlohmann::json::parse(job_res->body)["job_id"].get<long>();
  const std::string path = "/api/v1/jobs/" + std::to_string(job);
  std::vector<std::vector<double>> latencies(static_cast<std::size_t>(pollers));
  std::vector<std::vector<double>> running_latencies(static_cast<std::size_t>(pollers));
  // (latency, start offset in s) of each poll, to place the slowest ones in time.
  std::vector<std::vector<std::pair<double, double>>> timed(static_cast<std::size_t>(pollers));
  const auto poll_start = Clock::now();
  std::atomic<int> failures{0};
  std::atomic<int> running_seen{0};
  const auto stop_at = Clock::now() + std::chrono::seconds(poll_s);
  std::vector<std::thread> threads;
  for (int t = 0; t < pollers; ++t) {
    threads.emplace_back([&, t] {
      httplib::Client c("127.0.0.1", server.port);
      c.set_keep_alive(true);
      while (Clock::now() < stop_at) {
        const auto a = Clock::now();
        auto r = c.Get(path);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - a).count();
        if (!r || r->status != 200) {
          ++failures;
          continue;
        }
        if (r->body.find("\"running\"") != std::string::npos) {
          ++running_seen;
          running_latencies[static_cast<std::size_t>(t)].push_back(ms);
        }
        latencies[static_cast<std::size_t>(t)].push_back(ms);
        timed[static_cast<std::size_t>(t)].emplace_back(
            ms, std::chrono::duration<double>(a - poll_start).count());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    });
  }
  for (auto& t : threads) t.join();
  std::vector<double> all;
  for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
  std::printf(
      "polls: %zu in %d s by %d pollers (%d while the job was running), %d failed; "
      "p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
      all.size(), poll_s, pollers, running_seen.load(), failures.load(), quantile(all, 0.5),
      quantile(all, 0.99), quantile(all, 1.0));
  std::vector<double> running;
  for (const auto& l : running_latencies) running.insert(running.end(), l.begin(), l.end());
  std::printf("polls answered 'running': %zu; p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              running.size(), quantile(running, 0.5), quantile(running, 0.99),
              quantile(running, 1.0));

  std::vector<std::pair<double, double>> slowest;
  for (const auto& l : timed) slowest.insert(slowest.end(), l.begin(), l.end());
  std::sort(slowest.rbegin(), slowest.rend());
  std::printf("slowest polls (ms @ s after the first):");
  for (std::size_t i = 0; i < std::min<std::size_t>(5, slowest.size()); ++i)
    std::printf(" %.1f@%.2f", slowest[i].first, slowest[i].second);
  std::printf("\n");

  ::kill(server.pid, SIGTERM);
  int status = 0;
  ::waitpid(server.pid, &status, 0);
  // The server's own time for each poll (its request log), against what the clients saw.
  std::vector<double> served;
  std::ifstream log(dir / "serve.err");
  for (std::string line; std::getline(log, line);) {
    const auto at = line.find("GET " + path + " 200 ");
    const auto ms_end = line.find("ms id=");
    if (at == std::string::npos || ms_end == std::string::npos) continue;
    const auto ms_start = line.rfind(' ', ms_end);
    served.push_back(std::stod(line.substr(ms_start + 1, ms_end - ms_start - 1)));
  }
  std::printf("server-side poll time: %zu logged, p99 %.2f ms, max %.2f ms\n", served.size(),
              quantile(served, 0.99), quantile(served, 1.0));
  fs::remove_all(dir);
  return 0;
}
