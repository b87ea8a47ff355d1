// Sparse scans through the default pipeline (engine/pipeline/Analyze): at 200k points a scan,
// synth seed 7's lower face was once lost (a clutter crate taken for the segment); the
// density-chosen denoising leaf must keep both faces there, and at the size its leaf is
// chosen for.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

void expectCornersWithin(std::size_t points, std::uint64_t seed, double bound_mm) {
  SynthParams synth;
  synth.points = points;
  synth.seed = seed;
  synth.threads = 2;
  const SynthPair pair = synthesizePair(synth);
  AnalysisParams params;
  const Execution run{.seed = seed, .threads = 2};
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
  const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
  ASSERT_TRUE(upper.upper.has_value());
  ASSERT_TRUE(lower.lower.has_value());
  EXPECT_GT(lower.denoise_leaf_mm, params.voxel.min_leaf_mm);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_LT((upper.upper->corners[c].position_mm - pair.upper.face.corners_mm[c]).norm(),
              bound_mm);
    EXPECT_LT((lower.lower->corners[c].position_mm - pair.lower.face.corners_mm[c]).norm(),
              bound_mm);
  }
}

TEST(AnalyzeSparse, Seed7At200kPointsKeepsTheLowerFace) {
  expectCornersWithin(200'000, 7, 1.0);
}

TEST(AnalyzeSparse, Seed3At200kPoints) {
  expectCornersWithin(200'000, 3, 1.0);
}

}  // namespace
}  // namespace towerscan::engine
