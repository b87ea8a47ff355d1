// Each scan in a frame of its own, and a segment lying on its side (issue 13).
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <cmath>

namespace towerscan::engine {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d frameRotation(const SynthFrame& f) {
  const Eigen::Matrix3d about =
      Eigen::AngleAxisd(f.tilt_azimuth_deg * kDeg, Eigen::Vector3d::UnitZ()).matrix();
  return Eigen::AngleAxisd(f.yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).matrix() * about *
         Eigen::AngleAxisd(f.tilt_deg * kDeg, Eigen::Vector3d::UnitX()).matrix() *
         about.transpose();
}

SynthParams exactParams() {
  SynthParams p;
  p.points = 60'000;
  p.seed = 3;
  p.noise_mm = 0.0;
  p.labels = true;
  return p;
}

/// Largest distance of the scan's end-face points from the truth face plane.
double faceFlatness(const SynthScan& scan) {
  double worst = 0.0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.labels[i] != SynthSurface::EndFace) continue;
    const double h = std::abs(scan.face.frame.height(scan.cloud.world(i)));
    if (h < 100.0) worst = std::max(worst, h);  // the scan's other end face is far away
  }
  return worst;
}

TEST(ScanFrames, OwnFramesAreDrawnInRangeAndUsedAsStated) {
  const SynthParams p = ownFrames(exactParams(), 9);
  ASSERT_TRUE(p.upper_frame && p.lower_frame);
  for (const SynthFrame* f : {&*p.upper_frame, &*p.lower_frame}) {
    EXPECT_GE(f->tilt_deg, 0.0);
    EXPECT_LE(f->tilt_deg, 2.0);
    for (int a = 0; a < 2; ++a) {
      EXPECT_GE(std::abs(f->offset_mm[a]), 1e6);
      EXPECT_LE(std::abs(f->offset_mm[a]), 5e6);
    }
  }
  const SynthPair pair = synthesizePair(p);
  EXPECT_TRUE(pair.separate_frames);
  for (const auto& [scan, frame] :
       {std::pair{&pair.upper, *p.upper_frame}, std::pair{&pair.lower, *p.lower_frame}}) {
    EXPECT_LT((scan->design_to_scan.linear() - frameRotation(frame)).norm(), 1e-12);
    EXPECT_LT((scan->design_to_scan.translation() - frame.offset_mm).norm(), 1e-6);
    // The axis is the design z axis turned by the frame (N and N+1 lean by under 1 mrad).
    EXPECT_GT(scan->face.axis.dot(frameRotation(frame) * Eigen::Vector3d::UnitZ()), 1.0 - 1e-6);
    // The cloud is in that frame: its end-face points lie on the truth plane.
    EXPECT_LT(faceFlatness(*scan), 0.01);
    EXPECT_GT(scan->face.frame.x_axis.x(), 0.0);  // corner names in the scan's own plan frame
  }
}

TEST(ScanFrames, LyingSegmentHasAHorizontalAxisOnSupportsAboveLevelGround) {
  SynthParams p = exactParams();
  p.points = 200'000;
  p.upper_lying = true;
  const SynthPair pair = synthesizePair(p);
  const SynthScan& scan = pair.upper;
  EXPECT_TRUE(scan.lying);
  EXPECT_LT(std::abs(scan.face.axis.z()), 1e-3);  // horizontal: along −Y of its world
  EXPECT_GT(-scan.face.axis.y(), 1.0 - 1e-6);
  double ground_lo = 1e300;
  double ground_hi = -1e300;
  double wall_lo = 1e300;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const double z = scan.cloud.world(i).z();
    if (scan.labels[i] == SynthSurface::Ground) {
      ground_lo = std::min(ground_lo, z);
      ground_hi = std::max(ground_hi, z);
    }
    if (scan.labels[i] == SynthSurface::OuterWall) wall_lo = std::min(wall_lo, z);
  }
  EXPECT_LT(ground_hi - ground_lo, 1e-2);  // level ground
  // The segment rests on its side wall, support_height_mm above the ground (N's draws
  // tilt that wall by a few mm over its length).
  EXPECT_NEAR(wall_lo - ground_lo, p.support_height_mm, 10.0);
  // The stations in front of the upright end face see it at full density.
  EXPECT_GT(scan.points_by_surface[static_cast<std::size_t>(SynthSurface::EndFace)], 500U);
  EXPECT_LT(faceFlatness(scan), 0.01);
  // N+1 still stands: its axis is vertical.
  EXPECT_GT(pair.lower.face.axis.z(), 1.0 - 1e-6);
  EXPECT_FALSE(pair.lower.lying);
}

TEST(ScanFrames, DefaultPairKeepsOneFrame) {
  const SynthPair pair = synthesizePair(exactParams());
  EXPECT_FALSE(pair.separate_frames);
  EXPECT_TRUE(pair.upper.design_to_scan.isApprox(pair.lower.design_to_scan));
  for (const auto& c : pair.seated.corners) EXPECT_EQ(c.lower_corner, c.corner);
}

}  // namespace
}  // namespace towerscan::engine
