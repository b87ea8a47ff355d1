// CPU cost of the metrics on a request's path (route matching, counter, duration histogram)
// and of one /metrics rendering. Prints figures for docs/PERFORMANCE.md.
//   build-x/bench/metrics_bench [requests]

#include "api/Metrics.h"

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace {

double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  const long requests = argc > 1 ? std::atol(argv[1]) : 2000000;
  // A poll-heavy mix: job polls, scan documents, tower listings, uploads, unknown paths.
  const std::vector<std::pair<std::string, std::string>> mix = {
      {"GET", "/api/v1/jobs/1234"},
      {"GET", "/api/v1/scans/17/analysis"},
      {"GET", "/api/v1/towers/Tower%20North/assembly-checks"},
      {"PUT", "/api/v1/scans"},
      {"GET", "/api/v1/assembly-checks/12"},
      {"GET", "/favicon.ico"},
  };
  towerscan::api::Metrics metrics;
  const double start = cpuSeconds();
  for (long i = 0; i < requests; ++i) {
    const auto& [method, path] = mix[static_cast<std::size_t>(i) % mix.size()];
    metrics.countRequest(method, path, 200, 0.003);
  }
  const double counting = cpuSeconds() - start;

  const int renders = 200;
  std::size_t bytes = 0;
  const double render_start = cpuSeconds();
  for (int i = 0; i < renders; ++i) bytes = metrics.render({}).size();
  const double rendering = cpuSeconds() - render_start;

  std::printf("countRequest: %.0f ns CPU per request (%ld requests, %zu-path mix)\n",
              1e9 * counting / static_cast<double>(requests), requests, mix.size());
  std::printf("render: %.1f us CPU per /metrics body of %zu bytes\n", 1e6 * rendering / renders,
              bytes);
  return 0;
}
