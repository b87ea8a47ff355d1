// Synthetic towers: the truth of a tower without fabrication errors is plumb, a tilted one's
// truth chains the tilts, and a small tower's erection from its analysed scans lands on the
// truth (loose bounds at 600k points; bench/erection_bench gives the figures).
#include "engine/assembly/Erection.h"
#include "engine/core/Error.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/TowerSynth.h"

#include <gtest/gtest.h>

#include <vector>

namespace towerscan::engine {
namespace {

TowerSynthParams small(std::size_t segments) {
  TowerSynthParams p;
  p.segments = segments;
  p.scan.points = 600'000;
  p.scan.seed = 5;
  p.scan.threads = 2;
  return p;
}

TEST(TowerSynth, WithoutFabricationErrorsTheTruthIsPlumb) {
  TowerSynthParams p = small(3);
  p.scan.points = 20'000;
  p.max_face_tilt_mrad = 0.0;
  p.max_face_warp_mm = 0.0;
  p.warp_mismatch_mm = 0.0;
  p.corner_deviation_mm = 0.0;
  std::size_t scans = 0;
  const TowerSynthTruth t = synthesizeTower(p, [&](std::size_t k, SynthScan&& scan) {
    EXPECT_EQ(k, scans++);
    EXPECT_GT(scan.cloud.size(), 10'000U);
  });
  EXPECT_EQ(scans, 3U);
  ASSERT_EQ(t.joints.size(), 2U);
  EXPECT_NEAR(t.top.axis_offset_mm.norm(), 0.0, 1e-6);
  EXPECT_NEAR(t.top.height_mm, 3.0 * p.scan.height_mm, 1e-6);
  for (const auto& j : t.joints) EXPECT_NEAR(j.lean_mrad, 0.0, 1e-9);
}

TEST(TowerSynth, TheTruthChainsTheFaceTilts) {
  TowerSynthParams p = small(4);
  p.scan.points = 20'000;
  p.max_face_tilt_mrad = 0.5;
  const auto none = [](std::size_t, SynthScan&&) {};
  const TowerSynthTruth t = synthesizeTower(p, none);
  // The top offset is the sum over the segments of height × lean (small angles).
  double x = 0.0;
  double y = 0.0;
  for (std::size_t k = 1; k < 4; ++k) {
    x += 1e-3 * t.joints[k - 1].lean_xy_mrad.x() * p.scan.height_mm;
    y += 1e-3 * t.joints[k - 1].lean_xy_mrad.y() * p.scan.height_mm;
  }
  const Eigen::Vector2d first = t.joints[0].axis_offset_mm;
  EXPECT_GT(t.top.axis_offset_mm.norm(), 1.0);
  EXPECT_NEAR(t.top.axis_offset_mm.x(), first.x() + x, 0.2);
  EXPECT_NEAR(t.top.axis_offset_mm.y(), first.y() + y, 0.2);
  const TowerSynthTruth again = synthesizeTower(p, none);
  EXPECT_EQ(again.top.axis_offset_mm, t.top.axis_offset_mm);
  p.segments = 1;
  EXPECT_THROW((void)synthesizeTower(p, none), Error);
}

TEST(TowerSynth, TheErectionOfItsScansLandsOnTheTruth) {
  const TowerSynthParams p = small(3);
  const AnalysisParams params;
  const Execution run{.threads = 2};
  std::vector<ScanAnalysis> analyses(p.segments);
  const TowerSynthTruth t = synthesizeTower(p, [&](std::size_t k, SynthScan&& scan) {
    analyses[k] = analyzeScan(scan.cloud, params, run);
  });
  std::vector<ErectionSegment> segments(p.segments);
  for (std::size_t k = 0; k < p.segments; ++k) {
    segments[k] = {std::to_string(k), static_cast<long>(k + 1), &analyses[k], "", t.design_x[k]};
  }
  const ErectionResult r = erectTower(segments);
  ASSERT_TRUE(r.top.has_value());
  EXPECT_NEAR(r.top->point.axis_offset_mm.x(), t.top.axis_offset_mm.x(), 3.0);
  EXPECT_NEAR(r.top->point.axis_offset_mm.y(), t.top.axis_offset_mm.y(), 3.0);
  EXPECT_NEAR(r.top->point.height_mm, t.top.height_mm, 5.0);
  for (std::size_t i = 0; i < r.joints.size(); ++i) {
    ASSERT_TRUE(r.joints[i].at.has_value());
    EXPECT_NEAR(r.joints[i].at->lean_mrad, t.joints[i].lean_mrad, 0.3) << i;
    EXPECT_NEAR(r.joints[i].joint_lean_mrad, t.joints[i].joint_lean_mrad, 0.3) << i;
  }
}

}  // namespace
}  // namespace towerscan::engine
