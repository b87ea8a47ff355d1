// Read rate of the E57 reader (docs/PERFORMANCE.md, "Reading scans"). Writes a 4-station E57
// (0.1 mm scaled-integer x y z, 10-bit intensity, 2-bit invalid state, 4096 records a packet)
// of uniform points in a 12.6 x 8.4 x 6 m box, then reads it several times in a child process,
// so the child's peak RSS is the reader's own (about 8 MB of it the program).
//
//   e57_read_bench [DIR] [--points N] [--repeats R]

#include "engine/io/E57Writer.h"
#include "engine/io/ScanReader.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace towerscan;

std::vector<engine::E57Scan> stations(std::size_t points) {
  std::mt19937_64 rng(57);
  std::uniform_real_distribution<double> x(-6.3, 6.3);
  std::uniform_real_distribution<double> y(-4.2, 4.2);
  std::uniform_real_distribution<double> z(0.0, 6.0);
  std::vector<engine::E57Scan> scans(4);
  for (std::size_t s = 0; s < scans.size(); ++s) {
    engine::E57Scan& scan = scans[s];
    scan.rotation = Eigen::AngleAxisd(0.5 * static_cast<double>(s), Eigen::Vector3d::UnitZ());
    scan.translation_m = {10.0 * static_cast<double>(s), 5.0, 0.0};
    for (std::size_t i = s; i < points; i += scans.size()) {
      scan.points_m.emplace_back(x(rng), y(rng), z(rng));
      scan.invalid_state.push_back(0);
    }
  }
  return scans;
}

double peakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0 * 1.048576;  // KiB to MB
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path dir;
  std::size_t points = 10'000'000;
  int repeats = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--points" && i + 1 < argc) {
      points = std::stoul(argv[++i]);
    } else if (arg == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::stoi(argv[++i]));
    } else {
      dir = arg;
    }
  }
  const bool own_dir = dir.empty();
  if (own_dir) {
    dir = std::filesystem::temp_directory_path() / ("e57_read_bench-" + std::to_string(getpid()));
  }
  std::filesystem::create_directories(dir);
  const auto path = dir / "bench.e57";
  // Written by a child too, so the reading child does not inherit the writer's heap.
  const pid_t writer = fork();
  if (writer == 0) {
    engine::writeE57(path, stations(points));
    std::_Exit(0);
  }
  int written = 0;
  waitpid(writer, &written, 0);
  if (writer < 0 || !WIFEXITED(written) || WEXITSTATUS(written) != 0) return 1;

  std::fflush(stdout);
  const pid_t child = fork();
  if (child < 0) {
    std::perror("fork");
    return 1;
  }
  if (child == 0) {
    const double rss_before_mb = peakRssMb();
    const double file_mb = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
    std::vector<double> seconds;
    std::size_t read = 0;
    for (int r = 0; r < repeats; ++r) {
      const auto start = std::chrono::steady_clock::now();
      {
        const engine::ScanData data = engine::readScan(path);
        read = data.cloud.size();
      }
      seconds.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(seconds.begin(), seconds.end());
    const double median = seconds[seconds.size() / 2];
    // Points plus the station index per point.
    const double cloud_mb = static_cast<double>(read * (sizeof(engine::LocalPoint) + 2)) / 1e6;
    std::printf(
        "| file | points | MB | best s | median s | MB/s | Mpoints/s | cloud MB | peak RSS MB |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    std::printf("| E57, 4 stations | %zu | %.0f | %.3f | %.3f | %.0f | %.1f | %.0f | %.0f |\n",
                read, file_mb, seconds.front(), median, file_mb / median,
                static_cast<double>(read) / median / 1e6, cloud_mb, peakRssMb());
    std::printf("<!-- RSS before the first read %.0f MB -->\n", rss_before_mb);
    std::fflush(stdout);
    std::_Exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
  if (own_dir) std::filesystem::remove_all(dir);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 1;
}
