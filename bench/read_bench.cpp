// Read rates of the scan readers (docs/PERFORMANCE.md, "Reading scans"). Writes a 30M-point
// binary PLY and a 5M-point XYZ file, then reads each several times in a child process, so
// the child's peak RSS is the reader's own (the parent held the clouds while writing).
//
//   read_bench [DIR] [--ply-points N] [--xyz-points N] [--repeats R]

#include "engine/io/PlyWriter.h"
#include "engine/io/ScanReader.h"
#include "engine/io/XyzWriter.h"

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

/// Uniform points in a 12.6 x 8.4 x 6 m box around the origin (seeded).
engine::Cloud boxCloud(std::size_t points, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> x(-6300.0F, 6300.0F);
  std::uniform_real_distribution<float> y(-4200.0F, 4200.0F);
  std::uniform_real_distribution<float> z(0.0F, 6000.0F);
  engine::Cloud cloud;
  cloud.points.resize(points);
  for (auto& p : cloud.points) p = {x(rng), y(rng), z(rng)};
  return cloud;
}

double cpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e6;
}

double peakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

/// Reads `path` `repeats` times in a forked child and prints one result line.
void measure(const std::filesystem::path& path, const char* label, int repeats) {
  std::fflush(stdout);
  const pid_t child = fork();
  if (child < 0) {
    std::perror("fork");
    std::exit(1);
  }
  if (child > 0) {
    int status = 0;
    waitpid(child, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::exit(1);
    return;
  }
  const double rss_before_mb = peakRssMb();
  const double file_mb = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::vector<double> seconds;
  std::vector<double> cpu;
  std::size_t points = 0;
  for (int r = 0; r < repeats; ++r) {
    const double cpu_start = cpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    {
      const engine::ScanData data = engine::readScan(path);
      points = data.cloud.size();
    }  // freeing the cloud is part of a read's cost
    seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    cpu.push_back(cpuSeconds() - cpu_start);
  }
  std::sort(seconds.begin(), seconds.end());
  std::sort(cpu.begin(), cpu.end());
  const double median = seconds[seconds.size() / 2];
  const double cloud_mb = static_cast<double>(points * sizeof(engine::LocalPoint)) / 1e6;
  const double peak_mb = peakRssMb() * 1.048576;  // MiB to MB
  std::printf("| %s | %zu | %.0f | %.3f | %.3f | %.3f | %.0f | %.1f | %.0f | %.0f | %.2f |\n",
              label, points, file_mb, seconds.front(), median, cpu[cpu.size() / 2],
              file_mb / median, static_cast<double>(points) / median / 1e6, cloud_mb, peak_mb,
              peak_mb / cloud_mb);
  std::printf("<!-- %s: RSS before the first read %.0f MB -->\n", label, rss_before_mb * 1.048576);
  std::fflush(stdout);
  std::_Exit(0);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path dir;
  std::size_t ply_points = 30'000'000;
  std::size_t xyz_points = 5'000'000;
  int repeats = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--ply-points" && i + 1 < argc) {
      ply_points = std::stoul(argv[++i]);
    } else if (arg == "--xyz-points" && i + 1 < argc) {
      xyz_points = std::stoul(argv[++i]);
    } else if (arg == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::stoi(argv[++i]));
    } else {
      dir = arg;
    }
  }
  const bool own_dir = dir.empty();
  if (own_dir)
    dir = std::filesystem::temp_directory_path() / ("read_bench-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto ply = dir / "bench.ply";
  const auto xyz = dir / "bench.xyz";
  {
    const engine::Cloud cloud = boxCloud(ply_points, 1);
    engine::writePly(ply, cloud);  // binary little endian, float x y z
  }
  {
    const engine::Cloud cloud = boxCloud(xyz_points, 2);
    engine::writeXyz(xyz, cloud);  // "x y z", 3 decimals
  }
  std::printf("Reading scans: readScan, warm page cache, %d reads each, one thread\n\n", repeats);
  std::printf(
      "| file | points | MB | best s | median s | median CPU s | MB/s (median) | Mpoints/s | "
      "cloud MB | peak RSS MB | peak / cloud |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  measure(ply, "binary PLY (float)", repeats);
  measure(xyz, "XYZ text", repeats);
  if (own_dir) std::filesystem::remove_all(dir);
  return 0;
}
