// Preprocessing figures for docs/PERFORMANCE.md: voxel filters and denoising on a
// plate-box scene generated here (a 12.6 × 8.4 × 6 m thin-walled box with a chamber wall,
// standing on supports on a ground plane, clutter, 1 mm noise and 6 % uniform outliers).
// Usage: preprocess_bench [POINTS=1000000] [THREADS=2] [LEAF_MM=20] [MIN_POINTS=1]
// (MIN_POINTS: voxels with fewer points are dropped before denoising), or
// preprocess_bench synth [POINTS=1000000]: what denoising keeps of each surface of
// `towerscan synth` pairs, sharp and chamfered/turned/tilted/offset.
#include "engine/core/Stopwatch.h"
#include "engine/preprocess/Denoise.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/synth/SegmentSynth.h"

#include <sys/resource.h>
#include <time.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

namespace {

using towerscan::engine::Cloud;
using towerscan::engine::LocalPoint;

struct Rect {
  Eigen::Vector3f origin, u, v;  // a parallelogram: origin + s·u + t·v, s, t ∈ [0, 1]
  double share;                  // of the scene's points
};

Cloud plateBox(std::size_t points, std::uint64_t seed) {
  const float L = 12600, W = 8400, H = 6000, lift = 800;
  const Eigen::Vector3f X = Eigen::Vector3f::UnitX(), Y = Eigen::Vector3f::UnitY(),
                        Z = Eigen::Vector3f::UnitZ();
  std::vector<Rect> rects = {
      {{0, 0, lift}, L * X, H * Z, 0.14},
      {{0, W, lift}, L * X, H * Z, 0.14},
      {{0, 0, lift}, W * Y, H * Z, 0.09},
      {{L, 0, lift}, W * Y, H * Z, 0.09},
      {{L / 2, 0, lift}, W * Y, H * Z, 0.06},  // chamber wall
      {{0, 0, lift + H}, L * X, 60 * Y, 0.01},
      {{0, W - 60, lift + H}, L * X, 60 * Y, 0.01},
      {{0, 0, lift + H}, 60 * X, W * Y, 0.01},
      {{L - 60, 0, lift + H}, 60 * X, W * Y, 0.01},
      {{-8000, -8000, 0}, (L + 16000) * X, (W + 16000) * Y, 0.30},  // ground
  };
  for (const auto& c : {Eigen::Vector2f(0, 0), Eigen::Vector2f(L - 800, 0),
                        Eigen::Vector2f(0, W - 800), Eigen::Vector2f(L - 800, W - 800)})
    for (const auto& side : {Eigen::Vector3f(800, 0, 0), Eigen::Vector3f(0, 800, 0)}) {
      rects.push_back({{c.x(), c.y(), 0}, side, lift * Z, 0.0025});
      rects.push_back({Eigen::Vector3f(c.x(), c.y(), 0) + Eigen::Vector3f(800, 800, 0) - side, side,
                       lift * Z, 0.0025});
    }
  for (int k = 0; k < 4; ++k)  // clutter crates around the box
    rects.push_back({{-3000.f + 6000.f * float(k), -4000, 0}, 1500 * X, 1200 * Z, 0.01});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  std::normal_distribution<float> noise(0.f, 1.f);
  double total = 0;
  for (const auto& r : rects) total += r.share;
  Cloud cloud;
  cloud.origin_mm = {2.5e6, 1.1e6, 3.0e4};
  cloud.points.reserve(points);
  const auto outliers = static_cast<std::size_t>(0.06 * static_cast<double>(points));
  for (const auto& r : rects) {
    const auto n =
        static_cast<std::size_t>(r.share / total * static_cast<double>(points - outliers));
    for (std::size_t i = 0; i < n; ++i)
      cloud.points.push_back(r.origin + unit(rng) * r.u + unit(rng) * r.v +
                             Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
  }
  while (cloud.points.size() < points)
    cloud.points.push_back({-8000 + unit(rng) * (L + 16000), -8000 + unit(rng) * (W + 16000),
                            unit(rng) * (lift + H + 2000)});
  return cloud;
}

// Process CPU seconds: on a shared machine wall time depends on the neighbours' load.
double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double peakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// One line per stage: wall and CPU time, points in and out, peak RSS so far.
void report(const char* stage, double wall_ms, double cpu_s, std::size_t in, std::size_t out,
            const std::string& note = {}) {
  std::printf("%-16s %9.0f ms wall %8.2f s CPU %10zu -> %10zu  peak RSS %6.0f MiB  %s\n", stage,
              wall_ms, cpu_s, in, out, peakRssMiB(), note.c_str());
}

}  // namespace

// Share of each synth surface kept by 20 mm voxels + denoise + map back, per scan.
int synthReport(std::size_t points) {
  using namespace towerscan::engine;
  for (const bool turned : {false, true}) {
    SynthParams sp;
    sp.points = points;
    sp.labels = true;
    sp.threads = 2;
    if (turned) sp = chamferedTurnedTiltedOffset(sp);
    const SynthPair pair = synthesizePair(sp);
    for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
      const VoxelResult voxels = voxelDownsample(scan->cloud, {.leaf_mm = 20.0, .threads = 2});
      DenoiseParams dp;
      dp.threads = 2;
      const DenoiseResult r = denoise(voxels.cloud, dp);
      const std::vector<std::uint32_t> kept = expandToInput(voxels, r.kept, 2);
      std::array<double, kSynthSurfaceCount> total{}, in{};
      for (const auto l : scan->labels) total[static_cast<std::size_t>(l)] += 1;
      for (const auto i : kept) in[static_cast<std::size_t>(scan->labels[i])] += 1;
      std::printf("%s, %s scan: %zu points, removed %.1f %%, support cut %.0f mm\n",
                  turned ? "chamfered/turned/tilted/offset" : "sharp",
                  scan == &pair.upper ? "upper (N)" : "lower (N+1)", scan->cloud.size(),
                  100.0 * (1.0 - double(kept.size()) / double(scan->cloud.size())),
                  r.support_cut_mm);
      for (std::size_t s = 0; s < kSynthSurfaceCount; ++s)
        std::printf("  %-11s %8.0f points, %6.2f %% kept\n",
                    surfaceLabel(static_cast<SynthSurface>(s)), total[s],
                    total[s] > 0 ? 100.0 * in[s] / total[s] : 0.0);
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  using namespace towerscan::engine;
  if (argc > 1 && std::string(argv[1]) == "synth")
    return synthReport(argc > 2 ? std::stoull(argv[2]) : 1'000'000);
  const std::size_t points = argc > 1 ? std::stoull(argv[1]) : 1'000'000;
  const int threads = argc > 2 ? std::stoi(argv[2]) : 2;
  const double leaf_mm = argc > 3 ? std::stod(argv[3]) : 20.0;
  const int min_points = argc > 4 ? std::stoi(argv[4]) : 1;

  const Cloud cloud = plateBox(points, 1);
  std::printf("points %zu, threads %d, leaf %.0f mm, min points %d\n", cloud.size(), threads,
              leaf_mm, min_points);
  char note[200];

  double cpu = cpuSeconds();
  const VoxelResult voxels = voxelDownsample(cloud, {.leaf_mm = leaf_mm,
                                                     .record_point_voxel = true,
                                                     .min_points = min_points,
                                                     .threads = threads});
  std::snprintf(note, sizeof note, "%zu points in dropped voxels", voxels.dropped_points);
  report("voxel", voxels.elapsed_ms, cpuSeconds() - cpu, cloud.size(), voxels.cloud.size(), note);

  cpu = cpuSeconds();
  const VoxelResult adaptive = adaptiveVoxelDownsample(
      cloud, {.coarse_leaf_mm = 2 * leaf_mm, .fine_leaf_mm = leaf_mm / 2, .threads = threads});
  std::snprintf(note, sizeof note, "leaf %.0f/%.0f mm, %zu coarse voxels refined", 2 * leaf_mm,
                leaf_mm / 2, adaptive.refined_voxels);
  report("adaptive voxel", adaptive.elapsed_ms, cpuSeconds() - cpu, cloud.size(),
         adaptive.cloud.size(), note);

  DenoiseParams dp;
  dp.threads = threads;
  cpu = cpuSeconds();
  const DenoiseResult dn = denoise(voxels.cloud, dp);
  std::snprintf(note, sizeof note,
                "removed %.1f %%, %zu clusters, sigma_p %.1f mm, ground %s, support cut %.0f mm",
                100.0 * dn.removed_fraction, dn.cluster_count, dn.sigma_p_mm,
                dn.ground_found ? "yes" : "no", dn.support_cut_mm);
  report("denoise (voxels)", dn.elapsed_ms, cpuSeconds() - cpu, voxels.cloud.size(), dn.kept.size(),
         note);

  cpu = cpuSeconds();
  const Stopwatch map_clock;
  const std::vector<std::uint32_t> full = expandToInput(voxels, dn.kept, threads);
  std::snprintf(note, sizeof note, "removed %.1f %% of the full cloud",
                100.0 * (1.0 - double(full.size()) / double(cloud.size())));
  report("map back", map_clock.elapsedMs(), cpuSeconds() - cpu, voxels.cloud.size(), full.size(),
         note);

  if (points <= 5'000'000) {
    cpu = cpuSeconds();
    const DenoiseResult raw = denoise(cloud, dp);
    std::snprintf(note, sizeof note, "removed %.1f %%, %zu clusters, sigma_p %.1f mm",
                  100.0 * raw.removed_fraction, raw.cluster_count, raw.sigma_p_mm);
    report("denoise (full)", raw.elapsed_ms, cpuSeconds() - cpu, cloud.size(), raw.kept.size(),
           note);
  }
  return 0;
}
