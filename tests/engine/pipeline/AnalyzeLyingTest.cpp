// A segment lying on its side (issue 13): the axis is found horizontal, the end faces are
// its extremes along it, and which one is upper follows the up hint, else a stated default.
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace towerscan::engine {
namespace {

SynthPair lyingPair() {
  SynthParams sp;
  sp.points = 400'000;
  sp.seed = 6;
  sp.upper_lying = true;
  sp.threads = 2;
  return synthesizePair(sp);
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         std::numbers::pi;
}

bool saysLying(const ScanAnalysis& a) {
  return std::any_of(a.warnings.begin(), a.warnings.end(), [](const std::string& w) {
    return w.find("lies on its side") != std::string::npos;
  });
}

TEST(AnalyzeLying, TheUpHintNamesTheUpperFaceOnTheTrueEndPlane) {
  const SynthPair pair = lyingPair();
  ASSERT_TRUE(pair.upper.lying);
  AnalysisParams params;
  params.threads = 2;
  params.up_hint = pair.upper.face.axis;
  const ScanAnalysis a = analyzeScan(pair.upper.cloud, params);
  EXPECT_LT(angleDeg(a.axis, pair.upper.face.axis), 0.1);
  EXPECT_LT(std::abs(a.axis.z()), 0.01);  // horizontal
  EXPECT_TRUE(saysLying(a));
  ASSERT_TRUE(a.upper.has_value());
  // The face found is the true end plane. Not yet: its corners in the plane (85 mm off
  // on seed 6, see docs/PERFORMANCE.md), so only their height is asserted here.
  for (std::size_t c = 0; c < 4; ++c) {
    const Eigen::Vector3d d = a.upper->corners[c].position_mm - pair.upper.face.corners_mm[c];
    EXPECT_LT(std::abs(d.dot(a.axis)), 0.5) << cornerLabel(kCornerNames[c]);
  }
}

TEST(AnalyzeLying, WithoutAHintTheDefaultSenseIsUsedAndSaid) {
  const SynthPair pair = lyingPair();
  AnalysisParams params;
  params.threads = 2;
  const ScanAnalysis a = analyzeScan(pair.upper.cloud, params);
  EXPECT_TRUE(saysLying(a));
  // The truth's up points along −Y; the default sense is +Y, so the true upper face is ours
  // lower.
  EXPECT_LT(angleDeg(a.axis, -pair.upper.face.axis), 0.1);
  ASSERT_TRUE(a.lower.has_value());
  for (const auto& truth : pair.upper.face.corners_mm)
    EXPECT_LT(std::abs(a.lower->plane.signedDistance(truth)), 0.5);
}

}  // namespace
}  // namespace towerscan::engine
