// Per-stage figures of analyzeScan (engine/pipeline/Analyze): the preprocessing sub-stages,
// CPU time and peak RSS, and the leaf the denoising ran on.
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <map>

namespace towerscan::engine {
namespace {

SynthScan upperScan() {
  SynthParams synth;
  synth.points = 300000;
  synth.seed = 3;
  return synthesizePair(synth).upper;
}

TEST(AnalyzeStages, PreprocessingSubStagesCarryTimeMemoryAndPoints) {
  const SynthScan scan = upperScan();
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis a = analyzeScan(scan.cloud, params, run);
  std::map<std::string, StageTiming> by_name;
  for (const auto& t : a.timings) by_name[t.stage] = t;
  for (const char* stage : {"preprocess.voxel", "preprocess.denoise", "preprocess.map",
                            "preprocess", "faces", "contours.upper", "corners.upper"})
    ASSERT_TRUE(by_name.contains(stage)) << stage;
  const auto& voxel = by_name["preprocess.voxel"];
  EXPECT_EQ(voxel.points_in, scan.cloud.size());
  EXPECT_EQ(by_name["preprocess.denoise"].points_in, voxel.points_out);
  EXPECT_EQ(by_name["preprocess.map"].points_out, a.kept_points);
  EXPECT_GT(by_name["preprocess"].cpu_ms, 0.0);
  // A high-water mark: never falls from one stage to the next, and holds the cloud.
  const double cloud_mib = static_cast<double>(scan.cloud.size() * sizeof(LocalPoint)) / 1048576.0;
  double last = 0.0;
  for (const auto& t : a.timings) {
    EXPECT_GE(t.peak_rss_mib, last) << t.stage;
    last = t.peak_rss_mib;
  }
  EXPECT_GT(last, cloud_mib);
  // The budget raises the leaf far above 20 mm on a whole segment with its surroundings.
  EXPECT_GT(a.denoise_leaf_mm, 60.0);
  EXPECT_LT(voxel.points_out, 2 * params.voxel.max_voxels);
}

TEST(AnalyzeStages, NoBudgetKeepsTheFixedLeaf) {
  const SynthScan scan = upperScan();
  AnalysisParams params;
  const Execution run{.threads = 2};
  params.voxel.max_voxels = 0;
  const ScanAnalysis fixed = analyzeScan(scan.cloud, params, run);
  EXPECT_EQ(fixed.denoise_leaf_mm, params.voxel.min_leaf_mm);
  ASSERT_TRUE(fixed.upper.has_value());
  // Both routes find the same corners to well under a millimetre.
  params.voxel.max_voxels = AnalysisParams{}.voxel.max_voxels;
  const ScanAnalysis budget = analyzeScan(scan.cloud, params, run);
  ASSERT_TRUE(budget.upper.has_value());
  for (std::size_t c = 0; c < 4; ++c)
    EXPECT_LT((fixed.upper->corners[c].position_mm - budget.upper->corners[c].position_mm).norm(),
              0.3);
}

}  // namespace
}  // namespace towerscan::engine
