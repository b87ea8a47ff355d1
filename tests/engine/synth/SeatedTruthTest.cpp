// The seated truth of synthesizePair (docs/SYNTH.md, "Seated truth"), checked on cases whose
// answer follows by hand from the geometry.
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <cmath>

namespace towerscan::engine {
namespace {

/// No fabrication error: N exactly as designed, N+1 exactly on it.
SynthParams perfect(std::size_t points = 20'000) {
  SynthParams p;
  p.points = points;
  p.seed = 11;
  p.upper_deviation_mm = 0.0;
  p.next_min_error_mm = 0.0;
  p.next_max_error_mm = 0.0;
  return p;
}

const GapCellTruth* cellAt(const SeatedTruth& t, const Eigen::Vector2d& plan) {
  for (const auto& cell : t.cells) {
    if ((cell.centre_plan_mm - plan).cwiseAbs().maxCoeff() <= 0.5 * t.cell_mm) return &cell;
  }
  return nullptr;
}

TEST(SeatedTruth, PerfectPairInFramesOfTheirOwnHasNoSeatedError) {
  for (const std::uint64_t seed : {1U, 2U, 3U}) {
    SynthParams p = ownFrames(perfect(), seed);
    p.lower_lying = seed == 3;
    const SynthPair pair = synthesizePair(p);
    ASSERT_TRUE(pair.separate_frames);
    const SeatedTruth& t = pair.seated;
    for (const auto& c : t.corners) {
      EXPECT_LT(c.error_mm, 1e-6) << cornerLabel(c.corner) << " seed " << seed;
      // The seated transform carries N+1's own corner onto N's, across the two frames.
      const auto lower = static_cast<std::size_t>(c.lower_corner);
      const auto upper = static_cast<std::size_t>(c.corner);
      EXPECT_LT(
          (t.lower_to_upper * pair.lower.face.corners_mm[lower] - pair.upper.face.corners_mm[upper])
              .norm(),
          1e-5);
    }
    EXPECT_LT(t.lean_mrad, 1e-6);
    EXPECT_NEAR(t.contact_ratio, 1.0, 1e-12);
    EXPECT_LT(std::abs(t.max_gap_mm), 1e-6);
    EXPECT_LT(std::abs(t.min_gap_mm), 1e-6);
    EXPECT_NEAR(pair.upper.face.perpendicularity_mrad, 0.0, 1e-9);
  }
}

TEST(SeatedTruth, FaceTiltOfNBecomesTheLeanOfNext) {
  SynthParams p = perfect();
  p.upper_face_tilt_mrad = 0.5;
  const SynthPair pair = synthesizePair(p);
  EXPECT_NEAR(pair.upper.face.perpendicularity_mrad, 0.5, 1e-9);
  // Tilted towards +x: the face rises by tan(0.5 mrad) across the 12.6 m length.
  EXPECT_NEAR(pair.upper.face.perpendicularity_mm, std::tan(0.5e-3) * p.length_mm, 1e-6);
  EXPECT_NEAR(pair.lower.face.perpendicularity_mrad, 0.0, 1e-9);
  EXPECT_NEAR(pair.seated.lean_mrad, 0.5, 1e-6);
  EXPECT_NEAR(pair.seated.lean_mm_at_top, p.height_mm * std::sin(0.5e-3), 1e-6);
  EXPECT_NEAR(pair.seated.lean_direction_plan.x(), 1.0, 1e-6);
  // The faces still meet over their whole steel; the corners stay within a micrometre.
  EXPECT_NEAR(pair.seated.contact_ratio, 1.0, 1e-12);
  EXPECT_LT(pair.seated.max_in_plane_error_mm, 1e-3);
}

TEST(SeatedTruth, EqualFaceTiltsCancelOppositeOnesAdd) {
  SynthParams p = perfect();
  p.upper_face_tilt_mrad = 0.5;
  p.lower_face_tilt_mrad = 0.5;
  EXPECT_LT(synthesizePair(p).seated.lean_mrad, 1e-6);
  p.lower_face_tilt_azimuth_deg = 180.0;
  EXPECT_NEAR(synthesizePair(p).seated.lean_mrad, 1.0, 1e-6);
  p.upper_face_tilt_mrad = 0.0;
  p.lower_face_tilt_mrad = 0.3;
  p.lower_face_tilt_azimuth_deg = 90.0;
  const SynthPair pair = synthesizePair(p);
  EXPECT_NEAR(pair.lower.face.perpendicularity_mrad, 0.3, 1e-9);
  EXPECT_NEAR(pair.seated.lean_mrad, 0.3, 1e-6);
}

TEST(SeatedTruth, TwistIsTheStackTurnAndTheFitRemovesIt) {
  SynthParams p = perfect();
  p.twist_deg = 0.2;
  const SynthPair pair = synthesizePair(p);
  EXPECT_NEAR(pair.stack_twist_deg, 0.2, 1e-9);
  EXPECT_NEAR(pair.seated.fit_turn_deg, -0.2, 1e-9);
  // As stacked, each corner is off by the chord of 0.2° at half the diagonal (7.57 m).
  const double half_diagonal = 0.5 * std::hypot(p.length_mm, p.width_mm);
  EXPECT_NEAR(pair.max_error_mm, 2.0 * half_diagonal * std::sin(0.1 * M_PI / 180.0), 1e-6);
  EXPECT_NEAR(pair.min_error_mm, pair.max_error_mm, 1e-6);
  EXPECT_LT(pair.seated.max_in_plane_error_mm, 1e-6);
}

TEST(SeatedTruth, PropellerWarpRestsOnTheHighCornersAndOpensAtTheLowOnes) {
  SynthParams p = perfect();
  p.upper_face_warp_mm = 1.0;
  const SynthPair pair = synthesizePair(p);
  const SeatedTruth& t = pair.seated;
  // w = A·(2x/L)(2y/W): +A at bottom_left and top_right, −A at the other two. The section
  // is symmetric, so its centroid lies on the ridge between the high corners: N+1 balances
  // on them (rocking), level, about A above N's plane.
  EXPECT_TRUE(t.rocking);
  EXPECT_NEAR(t.rest_height_mm, 1.0, 0.01);
  EXPECT_LT(t.rest_slope.norm(), 1e-9);
  const double hx = 0.5 * p.length_mm - 30.0;
  const double hy = 0.5 * p.width_mm - 30.0;
  const GapCellTruth* high = cellAt(t, {-hx, -hy});
  const GapCellTruth* low = cellAt(t, {hx, -hy});
  ASSERT_NE(high, nullptr);
  ASSERT_NE(low, nullptr);
  EXPECT_LT(high->gap_mm, 0.1);
  EXPECT_NEAR(low->gap_mm, 2.0, 0.1);
  EXPECT_GE(t.min_gap_mm, -1e-6);  // nowhere do the faces overlap
  EXPECT_NEAR(t.max_gap_mm, 2.0, 0.1);
  // In contact (gap ≤ 0.5 mm) where w ≥ 0.5: a quarter of each side of the plate ring and
  // none of the chamber walls (|w| ≤ A/3 there), so a little under a quarter of the steel.
  EXPECT_GT(t.contact_ratio, 0.12);
  EXPECT_LT(t.contact_ratio, 0.25);
  // The corners are those of the end planes, which the warp does not move.
  EXPECT_LT(t.max_in_plane_error_mm, 1e-6);
}

TEST(SeatedTruth, NoWarpMeansFullContactAndGapCellsCoverTheSharedSteel) {
  const SynthParams p = perfect();
  const SynthPair pair = synthesizePair(p);
  const SeatedTruth& t = pair.seated;
  double overlap = 0.0;
  for (const auto& cell : t.cells) overlap += cell.overlap_mm2;
  // The shared steel is the whole end face (within the 5 mm sampling of its edges).
  EXPECT_NEAR(overlap / pair.upper.face.steel_area_mm2, 1.0, 0.01);
  EXPECT_EQ(t.contact_ratio, 1.0);
  EXPECT_FALSE(t.rocking);
}

}  // namespace
}  // namespace towerscan::engine
