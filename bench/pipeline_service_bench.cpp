// Issue 6 "through the service" for docs/PERFORMANCE.md "## Scaling": both scans of a synth
// pair uploaded to a fresh `towerscan serve` (both at once, streamed from disk), analysed by
// its workers, then checked (POST /api/v1/assembly-checks); the time from the first byte to
// the check report, each step's time, and the check's corners against truth.json.
// Traffic goes to 127.0.0.1 only.
//
//   pipeline_service_bench TOWERSCAN_BINARY PAIR_DIR [--workers 2]
// PAIR_DIR holds upper.ply, lower.ply and truth.json from `towerscan synth PAIR_DIR`.

#include "bench/support/ServeProcess.h"
#include "engine/core/Statistics.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;
namespace bench = towerscan::bench;
using bench::rssKb;
using bench::slurp;
using bench::startServe;
using towerscan::engine::quantile;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Upload {
  json answer;
  double seconds = 0.0;
  std::string error;
};

// Streams `file` as the request body in 1 MiB reads.
Upload upload(int port, const fs::path& file, const std::string& segment, int order) {
  Upload out;
  httplib::Client client("127.0.0.1", port);
  client.set_write_timeout(600, 0);
  client.set_read_timeout(600, 0);
  std::ifstream in(file, std::ios::binary);
  const auto size = static_cast<std::size_t>(fs::file_size(file));
  std::vector<char> buffer(1 << 20);
  const auto t0 = Clock::now();
  auto res = client.Put(
      "/api/v1/scans?tower=bench&segment=" + segment + "&order=" + std::to_string(order) +
          "&units=mm",
      size,
      [&](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        in.seekg(static_cast<std::streamoff>(offset));
        in.read(buffer.data(), static_cast<std::streamsize>(std::min(length, buffer.size())));
        sink.write(buffer.data(), static_cast<std::size_t>(in.gcount()));
        return true;
      },
      "application/octet-stream");
  out.seconds = since(t0);
  if (!res || res->status != 202)
    out.error = res ? res->body : httplib::to_string(res.error());
  else
    out.answer = json::parse(res->body);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: pipeline_service_bench TOWERSCAN_BINARY PAIR_DIR [--workers 2]\n";
    return 2;
  }
  const std::string binary = argv[1];
  const fs::path pair = argv[2];
  int workers = 2;
  for (int i = 3; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--workers") workers = std::stoi(argv[i + 1]);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const fs::path dir =
      fs::temp_directory_path() / ("towerscan-pipeline-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::signal(SIGPIPE, SIG_IGN);
  const bench::ServeProcess server =
      bench::startServe(binary, dir, {"--workers", std::to_string(workers)});
  int status = 0;
  try {
    const auto t0 = Clock::now();
    Upload up, low;
    std::thread a([&] { up = upload(server.port, pair / "upper.ply", "N", 1); });
    std::thread b([&] { low = upload(server.port, pair / "lower.ply", "N1", 2); });
    a.join();
    b.join();
    if (!up.error.empty() || !low.error.empty())
      throw std::runtime_error("upload failed: " + up.error + low.error);
    const double uploaded = since(t0);
    const double mb =
        static_cast<double>(fs::file_size(pair / "upper.ply") + fs::file_size(pair / "lower.ply")) /
        1e6;
    std::printf("uploads: %.0f MB in %.2f s (upper %.2f s, lower %.2f s, at once)\n", mb, uploaded,
                up.seconds, low.seconds);

    httplib::Client client("127.0.0.1", server.port);
    client.set_read_timeout(600, 0);
    double analysed = 0.0;
    for (const auto* u : {&up, &low}) {
      const std::string path = "/api/v1/jobs/" + std::to_string(u->answer["job_id"].get<long>());
      for (;;) {
        auto r = client.Get(path);
        if (!r || r->status != 200) throw std::runtime_error("job poll failed");
        const json job = json::parse(r->body);
        const std::string state = job["state"];
        if (state == "succeeded") break;
        if (state == "failed" || state == "cancelled")
          throw std::runtime_error("job " + state + ": " + job.dump());
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      analysed = since(t0);
    }
    std::printf("analyses done: %.2f s after the first byte\n", analysed);

    const json request = {{"upper_scan", up.answer["scan_id"]},
                          {"lower_scan", low.answer["scan_id"]},
                          {"tolerance_mm", 10}};
    auto r = client.Post("/api/v1/assembly-checks", request.dump(), "application/json");
    if (!r || r->status != 201)
      throw std::runtime_error("check failed: " + (r ? r->body : httplib::to_string(r.error())));
    const double total = since(t0);
    const json report = json::parse(r->body);
    std::printf("check report: %.2f s after the first byte (target <= 40 s)\n", total);

    const json truth = json::parse(slurp(pair / "truth.json"));
    double worst = 0.0;
    for (const char* side : {"upper", "lower"}) {
      const json& corners = truth[side]["face"]["corners"];
      for (const auto& [name, got] : report[side]["corners"].items()) {
        const json& want = corners.is_object() ? corners[name] : json();
        if (want.is_null()) continue;
        double d2 = 0.0;
        for (int k = 0; k < 3; ++k) d2 += std::pow(got[k].get<double>() - want[k].get<double>(), 2);
        worst = std::max(worst, std::sqrt(d2));
      }
    }
    std::printf("largest corner deviation from truth.json: %.3f mm\n", worst);
    for (const char* side : {"upper_scan", "lower_scan"}) {
      std::printf("  %s stages:", side);
      for (const auto& [stage, ms] : report["timings_ms"].items())
        if (stage.rfind(side, 0) == 0)
          std::printf(" %s %.0f ms;", stage.substr(std::string(side).size() + 1).c_str(),
                      ms.get<double>());
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::cerr << "pipeline_service_bench: " << e.what() << "\n";
    status = 1;
  }
  ::kill(server.pid, SIGTERM);
  int wstatus = 0;
  ::waitpid(server.pid, &wstatus, 0);
  std::error_code ec;
  fs::remove_all(dir, ec);
  return status;
}
