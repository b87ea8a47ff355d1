// Dense end faces (issue 14) until `towerscan synth` makes them: a synth pair whose compared
// faces get extra points drawn uniformly over a 60 mm plate ring inside the true outer outline
// (bench/support/DenseFaces), so that a share of each scan lies on its face at sub-mm
// spacing. Runs analyzeScan on both scans and checkAssembly; prints each stage's wall and CPU
// time and the points it used, and the worst corner against the truth. With OUTDIR, writes
// upper.ply and lower.ply for `towerscan check` instead.
// Usage: dense_face_bench [POINTS=1000000] [FACE_SHARE=0.3] [SEED=1] [THREADS=2] [CHAMFER=0]
//                         [OUTDIR or -] [CONTOUR_CELL_MM=2]
#include "bench/support/DenseFaces.h"

#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Stopwatch.h"
#include "engine/io/PlyWriter.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

using namespace towerscan::engine;

double worstCorner(const FaceAnalysis& face, const FaceTruth& truth) {
  double worst = 0.0;
  for (std::size_t c = 0; c < 4; ++c)
    worst = std::max(worst, (face.corners[c].position_mm - truth.corners_mm[c]).norm());
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t points = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1'000'000;
  const double share = argc > 2 ? std::strtod(argv[2], nullptr) : 0.3;
  const std::uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2;
  const double chamfer = argc > 5 ? std::strtod(argv[5], nullptr) : 0.0;
  const char* outdir = argc > 6 && std::string(argv[6]) != "-" ? argv[6] : nullptr;
  const double cell =
      argc > 7 ? std::strtod(argv[7], nullptr) : AnalysisParams{}.contour_sample.cell_mm;

  SynthParams sp;
  sp.points = points;
  sp.seed = seed;
  sp.threads = threads;
  if (chamfer > 0.0) sp = chamferedTurnedTiltedOffset(sp);
  sp.chamfer_mm = chamfer;
  const Stopwatch synth_clock;
  SynthPair pair = synthesizePair(sp);
  towerscan::bench::densifyPair(pair, share, seed);
  std::printf("pair: %zu + %zu points, face share %.2f, chamfer %.0f mm, synth+densify %.0f ms\n",
              pair.upper.cloud.size(), pair.lower.cloud.size(), share, chamfer,
              synth_clock.elapsedMs());
  if (outdir != nullptr) {
    std::filesystem::create_directories(outdir);
    writePly(std::filesystem::path(outdir) / "upper.ply", pair.upper.cloud);
    writePly(std::filesystem::path(outdir) / "lower.ply", pair.lower.cloud);
    std::printf("wrote %s/upper.ply and lower.ply\n", outdir);
    return 0;
  }
  AnalysisParams params;
  const Execution run{.threads = threads};
  params.contour_sample.cell_mm = cell;
  const Stopwatch clock;
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
  const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
  if (!upper.upper || !lower.lower) {
    std::printf("a compared face was not found\n");
    return 1;
  }
  const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, {});
  const double total = clock.elapsedMs();
  for (const auto* a : {&upper, &lower}) {
    std::printf("%s scan:", a == &upper ? "upper" : "lower");
    for (const auto& t : a->timings)
      std::printf(" %s %.0f/%.0f ms (%zu→%zu, used %zu);", t.stage.c_str(), t.elapsed_ms, t.cpu_ms,
                  t.points_in, t.points_out, t.points_used);
    std::printf("\n");
  }
  std::printf(
      "analyse+check %.0f ms wall; worst corner upper %.3f mm, lower %.3f mm; max error %.3f "
      "(truth %.3f)\n",
      total, worstCorner(*upper.upper, pair.upper.face), worstCorner(*lower.lower, pair.lower.face),
      report.max_error_mm, pair.max_error_mm);
  return 0;
}
