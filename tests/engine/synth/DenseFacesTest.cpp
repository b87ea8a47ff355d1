// Dense end faces and mixed pixels at their rim (SynthParams::face_share, issue 14).
#include "engine/synth/SegmentSynth.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace towerscan::engine {
namespace {

SynthParams denseParams(std::size_t points = 200'000) {
  SynthParams p = denseFaces(SynthParams{});
  p.points = points;
  p.seed = 5;
  p.labels = true;
  return p;
}

std::size_t count(const SynthScan& scan, SynthSurface surface) {
  return scan.points_by_surface[static_cast<std::size_t>(surface)];
}

TEST(DenseFaces, PutAThirdOfThePointsOnTheFaceAndKeepTheBudget) {
  const SynthParams p = denseParams();
  const SynthPair pair = synthesizePair(p);
  for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
    const double n = static_cast<double>(scan->cloud.size());
    EXPECT_NEAR(n, static_cast<double>(p.points), 0.03 * static_cast<double>(p.points));
    const double share = static_cast<double>(count(*scan, SynthSurface::EndFace)) / n;
    EXPECT_GE(share, 0.20);
    EXPECT_LE(share, 0.35);
    EXPECT_EQ(count(*scan, SynthSurface::Outlier),
              static_cast<std::size_t>(std::llround(0.06 * static_cast<double>(p.points))));
    // Only the face the stations look at is dense: all its points lie on it.
    std::size_t on_face = 0;
    for (std::size_t i = 0; i < scan->cloud.size(); ++i) {
      if (scan->labels[i] != SynthSurface::EndFace) continue;
      on_face += std::abs(scan->face.frame.height(scan->cloud.world(i))) < 10.0 ? 1 : 0;
    }
    EXPECT_EQ(on_face, count(*scan, SynthSurface::EndFace));
  }
  // The sparse model elsewhere is untouched by the option: no mixed pixels without it.
  SynthParams sparse = p;
  sparse.face_share = 0.0;
  sparse.mixed_pixel_share = 0.0;
  const SynthPair plain = synthesizePair(sparse);
  EXPECT_EQ(count(plain.upper, SynthSurface::MixedPixel), 0U);
  EXPECT_LT(count(plain.upper, SynthSurface::EndFace), p.points / 50);
}

TEST(DenseFaces, SpacingFollowsFromTheShareAndTheSteelArea) {
  // 0.3 of 2M points on the 3.3 m² of steel of a face: about 2.4 mm apart.
  const SynthParams p = denseParams(2'000'000);
  const SynthPair pair = synthesizePair(p);
  const double spacing = std::sqrt(pair.upper.face.steel_area_mm2 /
                                   static_cast<double>(count(pair.upper, SynthSurface::EndFace)));
  EXPECT_GT(spacing, 2.0);
  EXPECT_LT(spacing, 3.0);
  EXPECT_GT(pair.upper.face.steel_area_mm2, 3.0e6);
  EXPECT_LT(pair.upper.face.steel_area_mm2, 3.8e6);
}

TEST(DenseFaces, MixedPixelsLieBehindTheRimOnTheirLineOfSight) {
  SynthParams p = denseParams();
  p.noise_mm = 0.0;
  const SynthPair pair = synthesizePair(p);
  for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
    const FaceTruth& face = scan->face;
    const std::size_t mixed = count(*scan, SynthSurface::MixedPixel);
    const double budget = 0.02 * 0.3 * static_cast<double>(p.points);
    EXPECT_GT(static_cast<double>(mixed), 0.5 * budget);  // most beams find a background
    EXPECT_LT(static_cast<double>(mixed), 1.05 * budget);
    std::size_t far = 0;
    for (std::size_t i = 0; i < scan->cloud.size(); ++i) {
      if (scan->labels[i] != SynthSurface::MixedPixel) continue;
      const Eigen::Vector3d q = scan->cloud.world(i);
      const Eigen::Vector3d st = scan->stations[scan->cloud.station[i]].position_mm;
      // Where the line of sight crosses the face plane: on the face, at the rim.
      const double hs = face.frame.height(st);
      const double hq = face.frame.height(q);
      ASSERT_NE(hs, hq);
      const Eigen::Vector3d cross = st + (hs / (hs - hq)) * (q - st);
      const Eigen::Vector2d plan = face.frame.toPlan(cross);
      // Inside the outline grown by the band (the outer rim) or further in (the inner rims).
      const auto& v = face.outline_plan.vertices_mm;
      double inside = 1e300;
      for (std::size_t k = 0; k < v.size(); ++k) {
        const Eigen::Vector2d edge = (v[(k + 1) % v.size()] - v[k]).normalized();
        const Eigen::Vector2d to = plan - v[k];
        inside = std::min(inside, edge.x() * to.y() - edge.y() * to.x());
      }
      EXPECT_GT(inside, -3.0);
      // Not in front of the face: behind it, seen from the station, by up to the scene's depth.
      EXPECT_GE((q - st).norm(), (cross - st).norm() - 0.01);  // float coordinates
      EXPECT_LT((q - st).norm() - (cross - st).norm(), 60'000.0);
      EXPECT_LE(std::abs(hq), p.height_mm + p.support_height_mm + 1.0);
      far += std::abs(hq) > 10.0 ? 1 : 0;
    }
    EXPECT_GT(far, mixed / 10);  // many blend with a far background
  }
}

TEST(DenseFaces, SiteLikeScansDoNotDependOnTheThreadCount) {
  SynthParams p = ownFrames(denseParams(), 2);
  p.upper_lying = true;
  p.lower_face_warp_mm = 0.5;
  p.threads = 1;
  const SynthPair one = synthesizePair(p);
  p.threads = 3;
  const SynthPair three = synthesizePair(p);
  EXPECT_TRUE(one.upper.cloud.points == three.upper.cloud.points);
  EXPECT_TRUE(one.lower.cloud.points == three.lower.cloud.points);
  EXPECT_TRUE(one.lower.labels == three.lower.labels);
  EXPECT_GT(count(one.upper, SynthSurface::MixedPixel), 0U);
}

TEST(DenseFaces, InvalidSharesAreRefused) {
  SynthParams p = denseParams(20'000);
  p.face_share = 0.7;
  EXPECT_THROW((void)synthesizePair(p), Error);
  p = denseParams(20'000);
  p.face_share = 0.0;  // mixed pixels need dense faces
  EXPECT_THROW((void)synthesizePair(p), Error);
}

}  // namespace
}  // namespace towerscan::engine
