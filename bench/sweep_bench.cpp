// A synth sweep for docs/ACCURACY.md and docs/PERFORMANCE.md: the default pipeline
// (analyzeScan on both scans, then checkAssembly) on synthetic pairs over a range of seeds,
// each corner against the truth, with the process CPU time per scan.
// Usage: sweep_bench [POINTS=1000000] [FIRST_SEED=1] [LAST_SEED=10] [THREADS=2] [HARD=0]
//                    [DENOISE_LEAF_MM]  (a fixed leaf instead of the voxel budget)
// SWEEP_VERBOSE=1 in the environment prints each stage's points and CPU time.
// HARD=1: chamfered 250 mm, turned 12°, tilted 0.4°, offset (2.5e6, 1.1e6, 3e4) mm.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <ctime>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

using namespace towerscan::engine;

/// Synthetic pairs are generated stacked, in one frame: compared as they lie.
const AssemblyParams kSite = [] {
  AssemblyParams p;
  p.mode = PlacementMode::Site;
  return p;
}();

double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t points = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1'000'000;
  const std::uint64_t first = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const std::uint64_t last = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 10;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2;
  const bool hard = argc > 5 && std::atoi(argv[5]) != 0;
  const bool verbose = std::getenv("SWEEP_VERBOSE") != nullptr;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::printf("sweep_bench: %zu points per scan, seeds %llu-%llu, %d threads, %s\n", points,
              static_cast<unsigned long long>(first), static_cast<unsigned long long>(last),
              threads, hard ? "chamfered 250 mm, turned 12°, tilted 0.4°, offset" : "sharp");
  AnalysisParams params;
  Execution run{.threads = threads};
  if (argc > 6) {
    params.voxel.min_leaf_mm = std::atof(argv[6]);
    params.voxel.max_voxels = 0;
  }
  double worst = 0.0, worst_dev = 0.0, cpu_total = 0.0;
  int failures = 0;
  for (std::uint64_t seed = first; seed <= last; ++seed) {
    SynthParams synth;
    synth.points = points;
    synth.seed = seed;
    synth.threads = threads;
    if (hard) synth = chamferedTurnedTiltedOffset(synth);
    const SynthPair pair = synthesizePair(synth);
    run.seed = seed;
    std::printf("seed %3llu ", static_cast<unsigned long long>(seed));
    try {
      const double cpu0 = processCpuMs();
      const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
      const double cpu1 = processCpuMs();
      const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
      const double cpu2 = processCpuMs();
      cpu_total += cpu2 - cpu0;
      if (!upper.upper || !lower.lower) {
        std::printf("face missing (upper %s, lower %s)\n", upper.upper ? "found" : "MISSING",
                    lower.lower ? "found" : "MISSING");
        ++failures;
        continue;
      }
      const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, kSite);
      double corner = 0.0, dev = 0.0;
      for (std::size_t c = 0; c < 4; ++c) {
        corner = std::max(
            {corner, (upper.upper->corners[c].position_mm - pair.upper.face.corners_mm[c]).norm(),
             (lower.lower->corners[c].position_mm - pair.lower.face.corners_mm[c]).norm()});
        dev = std::max(dev, std::abs(report.pairs[c].error_mm - pair.errors[c].error_mm));
      }
      worst = std::max(worst, corner);
      worst_dev = std::max(worst_dev, dev);
      failures += corner > 1.0 || dev > 1.0;
      std::printf(
          "max corner %.3f mm  max error dev %.3f mm  CPU upper %.0f ms lower %.0f ms  leaf %.0f / "
          "%.0f mm\n",
          corner, dev, cpu1 - cpu0, cpu2 - cpu1, upper.denoise_leaf_mm, lower.denoise_leaf_mm);
      if (verbose)
        for (const auto* a : {&upper, &lower}) {
          std::printf("  ");
          for (const auto& t : a->timings)
            std::printf(" %s %zu→%zu %.0f ms CPU;", t.stage.c_str(), t.points_in, t.points_out,
                        t.cpu_ms);
          std::printf("\n");
        }
    } catch (const Error& e) {
      std::printf("ERROR %s\n", e.what());
      ++failures;
    }
  }
  const auto pairs = static_cast<double>(last - first + 1);
  std::printf(
      "worst corner %.3f mm, worst error dev %.3f mm, %d pairs failing 1 mm, mean CPU "
      "%.0f ms a pair\n",
      worst, worst_dev, failures, cpu_total / pairs);
  return failures == 0 ? 0 : 1;
}
