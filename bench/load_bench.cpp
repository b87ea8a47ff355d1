// Load figures for docs/PERFORMANCE.md "## Load" (issue 7): 4 uploaders streaming 200 MB
// scans back to back and 50 status pollers, for 60 s, against one `towerscan serve`, while
// a feeder keeps a 1M-point analysis running. Loopback only, bounded in time; counts every
// request that did not get its expected status, samples the server's VmRSS every 50 ms and
// prints the poll latencies.
//
//   build/bench/load_bench [TOWERSCAN_BINARY] [--seconds 60] [--upload-mb 200]
//                          [--uploaders 4] [--pollers 50]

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
#include <mutex>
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

// A PLY that declares one vertex and carries `bytes` in all: its job reads 12 bytes and
// ends at once, so the uploads load the server's streaming path, not the engine.
std::string plyHeader() {
  return "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string binary = (fs::path(argv[0]).parent_path().parent_path() / "towerscan").string();
  int seconds = 60;
  std::uint64_t upload_mb = 200;
  int uploaders = 4;
  int pollers = 50;
  int i = 1;
  if (argc > 1 && argv[1][0] != '-') binary = argv[i++];
  for (; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--seconds") seconds = std::stoi(argv[i + 1]);
    if (flag == "--upload-mb") upload_mb = std::stoull(argv[i + 1]);
    if (flag == "--uploaders") uploaders = std::stoi(argv[i + 1]);
    if (flag == "--pollers") pollers = std::stoi(argv[i + 1]);
  }
  const fs::path dir = fs::temp_directory_path() / ("towerscan-load-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::signal(SIGPIPE, SIG_IGN);

  const std::string synth_cmd =
      binary + " synth " + (dir / "synth").string() + " --points 1000000 --seed 5 >/dev/null 2>&1";
  if (std::system(synth_cmd.c_str()) != 0) {
    std::cerr << "synth failed (binary " << binary << ")\n";
    return 1;
  }
  const std::string scan = slurp(dir / "synth" / "upper.ply");
  const bench::ServeProcess server =
      startServe(binary, dir, {"--workers", "1", "--max-concurrent-uploads", "8"});
  const long rss_idle = rssKb(server.pid);

  std::atomic<bool> done{false};
  std::atomic<long> rss_peak{rss_idle};
  std::atomic<long> job_to_poll{0};
  std::atomic<int> failed{0};
  std::atomic<int> uploads_done{0};
  std::atomic<int> analyses_done{0};
  std::atomic<std::uint64_t> uploaded_bytes{0};
  std::mutex failure_mutex;
  std::vector<std::string> failure_examples;
  const auto failure = [&](const std::string& what) {
    ++failed;
    std::lock_guard lock(failure_mutex);
    if (failure_examples.size() < 5) failure_examples.push_back(what);
  };
  const auto describe = [](const httplib::Result& r) {
    return r ? std::to_string(r->status) + " " + r->body.substr(0, 200)
             : httplib::to_string(r.error());
  };

  std::thread sampler([&] {
    while (!done) {
      rss_peak = std::max(rss_peak.load(), rssKb(server.pid));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });

  // Keeps one analysis running: uploads the 1M-point scan again when the last one ended.
  std::thread feeder([&] {
    httplib::Client c("127.0.0.1", server.port);
    c.set_read_timeout(120, 0);
    c.set_write_timeout(120, 0);
    int n = 0;
    while (!done) {
      auto r = c.Put("/api/v1/scans?tower=load&segment=feed" + std::to_string(n++) + "&units=mm",
                     scan, "application/octet-stream");
      if (!r || r->status != 202) {
        failure("feeder upload: " + describe(r));
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        continue;
      }
      const long job = nlohmann::json::parse(r->body)["job_id"].get<long>();
      job_to_poll = job;
      while (!done) {
        auto j = c.Get("/api/v1/jobs/" + std::to_string(job));
        if (!j || j->status != 200) {
          failure("feeder poll: " + describe(j));
          break;
        }
        const std::string state = nlohmann::json::parse(j->body)["state"];
        if (state == "succeeded" || state == "failed" || state == "cancelled") {
          ++analyses_done;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  });
  while (job_to_poll == 0 && !done) std::this_thread::sleep_for(std::chrono::milliseconds(10));

  const auto stop_at = Clock::now() + std::chrono::seconds(seconds);
  const std::string header = plyHeader();
  const std::uint64_t total = upload_mb * 1000000;
  std::vector<std::thread> threads;
  for (int u = 0; u < uploaders; ++u) {
    threads.emplace_back([&, u] {
      std::string chunk(1 << 20, '\0');
      for (std::size_t k = 0; k < chunk.size(); ++k)
        chunk[k] = static_cast<char>((k * 2654435761u + static_cast<std::size_t>(u)) >> 24);
      httplib::Client c("127.0.0.1", server.port);
      c.set_read_timeout(120, 0);
      c.set_write_timeout(120, 0);
      for (int n = 0; Clock::now() < stop_at; ++n) {
        auto r = c.Put(
            "/api/v1/scans?tower=load&segment=up" + std::to_string(u) + "-" + std::to_string(n) +
                "&units=mm",
            total,
            [&](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
              if (offset < header.size()) {
                return sink.write(header.data() + offset, header.size() - offset);
              }
              return sink.write(chunk.data(), std::min<std::size_t>(length, chunk.size()));
            },
            "application/octet-stream");
        if (!r || r->status != 202) {
          failure("upload: " + describe(r));
          continue;
        }
        ++uploads_done;
        uploaded_bytes += total;
      }
    });
  }
  std::vector<std::vector<double>> latencies(static_cast<std::size_t>(pollers));
  for (int t = 0; t < pollers; ++t) {
    threads.emplace_back([&, t] {
      httplib::Client c("127.0.0.1", server.port);
      c.set_keep_alive(true);
      while (Clock::now() < stop_at) {
        const auto a = Clock::now();
        auto r = c.Get("/api/v1/jobs/" + std::to_string(job_to_poll.load()));
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - a).count();
        if (!r || r->status != 200) {
          failure("poll: " + describe(r));
        } else {
          latencies[static_cast<std::size_t>(t)].push_back(ms);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    });
  }
  const auto started = Clock::now();
  for (auto& t : threads) t.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
  done = true;
  feeder.join();
  sampler.join();

  std::vector<double> all;
  for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
  std::printf("load: %d s, %d uploaders x %llu MB, %d pollers, one 1M-point analysis at a time\n",
              seconds, uploaders, static_cast<unsigned long long>(upload_mb), pollers);
  std::printf("uploads: %d done, %.0f MB in %.1f s = %.0f MB/s in all; analyses: %d done\n",
              uploads_done.load(), static_cast<double>(uploaded_bytes.load()) / 1e6, elapsed,
              static_cast<double>(uploaded_bytes.load()) / 1e6 / elapsed, analyses_done.load());
  std::printf("polls: %zu, p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", all.size(), quantile(all, 0.5),
              quantile(all, 0.99), quantile(all, 1.0));
  std::printf("failed requests: %d\n", failed.load());
  for (const auto& f : failure_examples) std::printf("  e.g. %s\n", f.c_str());
  std::printf("server VmRSS: %.1f MB idle, %.1f MB peak\n", static_cast<double>(rss_idle) / 1024.0,
              static_cast<double>(rss_peak.load()) / 1024.0);

  ::kill(server.pid, SIGTERM);
  int status = 0;
  ::waitpid(server.pid, &status, 0);
  fs::remove_all(dir);
  return failed == 0 ? 0 : 1;
}
