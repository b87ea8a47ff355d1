#include "engine/preprocess/VoxelDownsample.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>

namespace towerscan::engine {
namespace {

// Voxels are anchored at the cloud's minimum corner, here (0, 0, 0).
Cloud threeVoxels() {
  Cloud c;
  c.origin_mm = {2.5e6, 1.1e6, 3.0e4};
  c.points = {{0, 0, 0}, {2, 4, 6}, {9, 9, 9}, {10, 0, 0}, {14, 0, 0}, {0, 0, 25}};
  return c;
}

void expectNear(const LocalPoint& a, const LocalPoint& b, float tol = 1e-4f) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

TEST(VoxelDownsampleTest, KnownVoxelsGiveKnownCentroids) {
  const Cloud c = threeVoxels();
  const VoxelResult r = voxelDownsample(c, {.leaf_mm = 10.0});
  ASSERT_EQ(r.cloud.size(), 3u);
  EXPECT_EQ(r.cloud.origin_mm, c.origin_mm);
  expectNear(r.cloud.points[0], {11.f / 3, 13.f / 3, 5.f});
  expectNear(r.cloud.points[1], {12.f, 0.f, 0.f});
  expectNear(r.cloud.points[2], {0.f, 0.f, 25.f});
  EXPECT_EQ(r.counts, (std::vector<std::uint32_t>{3, 2, 1}));
  EXPECT_EQ(r.point_voxel, (std::vector<std::uint32_t>{0, 0, 0, 1, 1, 2}));
  EXPECT_EQ(r.input_points, 6u);
  EXPECT_DOUBLE_EQ(r.kept_fraction, 0.5);
}

TEST(VoxelDownsampleTest, ExpandMapsKeptVoxelsBackToInputPoints) {
  const Cloud c = threeVoxels();
  const VoxelResult r = voxelDownsample(c, {.leaf_mm = 10.0});
  const std::vector<std::uint32_t> kept = {2, 0};
  EXPECT_EQ(expandToInput(r, kept, 2), (std::vector<std::uint32_t>{0, 1, 2, 5}));
  const std::vector<std::uint32_t> bad = {3};
  EXPECT_THROW((void)expandToInput(r, bad), Error);
  const VoxelResult unrecorded = voxelDownsample(c, {.leaf_mm = 10.0, .record_point_voxel = false});
  EXPECT_TRUE(unrecorded.point_voxel.empty());
  EXPECT_THROW((void)expandToInput(unrecorded, kept), Error);
}

TEST(VoxelDownsampleTest, KeepingInPlaceMatchesExpandAndSelect) {
  Cloud c = threeVoxels();
  c.station = {0, 1, 2, 3, 4, 5};
  const VoxelResult r = voxelDownsample(c, {.leaf_mm = 10.0});
  const std::vector<std::uint32_t> kept = {2, 0};
  const Cloud copy = selectPoints(c, expandToInput(r, kept));
  keepInputPoints(r, kept, c);
  EXPECT_EQ(c.points, copy.points);
  EXPECT_EQ(c.station, (std::vector<std::uint16_t>{0, 1, 2, 5}));
  EXPECT_EQ(c.origin_mm, copy.origin_mm);
  Cloud shorter = threeVoxels();
  shorter.points.pop_back();
  EXPECT_THROW(keepInputPoints(r, kept, shorter), Error);
}

TEST(VoxelDownsampleTest, SparseVoxelsAreDroppedAndMapToNoVoxel) {
  const Cloud c = threeVoxels();
  const VoxelResult r = voxelDownsample(c, {.leaf_mm = 10.0, .min_points = 2});
  ASSERT_EQ(r.cloud.size(), 2u);
  expectNear(r.cloud.points[1], {12.f, 0.f, 0.f});
  EXPECT_EQ(r.counts, (std::vector<std::uint32_t>{3, 2}));
  EXPECT_EQ(r.dropped_points, 1u);
  EXPECT_EQ(r.point_voxel, (std::vector<std::uint32_t>{0, 0, 0, 1, 1, kNoVoxel}));
  const std::vector<std::uint32_t> both = {0, 1};
  EXPECT_EQ(expandToInput(r, both), (std::vector<std::uint32_t>{0, 1, 2, 3, 4}));
  EXPECT_THROW((void)voxelDownsample(c, {.leaf_mm = 10.0, .min_points = 4}), Error);
}

// A dense end face holds most of the points in a few voxels; the sparse ground around it
// must not be dropped as outliers for holding a small share of a face voxel's points (it
// was: the typical count was the face's, the ground then filled too little of its extent
// for the denoising to remove it, and the walls drowned in the plane sample).
TEST(VoxelDownsampleTest, ADenseFaceDoesNotMakeTheSparseGroundOutliers) {
  Cloud c;
  c.origin_mm = {2.5e6, 1.1e6, 3.0e4};
  // Ground: 100 × 100 voxels of 100 mm, 30 points each (300,000 points).
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j)
      for (int k = 0; k < 30; ++k)
        c.points.emplace_back(100.0f * static_cast<float>(i) + 5.0f + 2.5f * static_cast<float>(k),
                              100.0f * static_cast<float>(j) + 50.0f, 50.0f);
  // A dense face strip: 50 voxels of 8,000 points each (400,000 points, 57 % of the cloud, a
  // third of it in 0.3 % of the voxels).
  for (int i = 0; i < 50; ++i)
    for (int k = 0; k < 8000; ++k)
      c.points.emplace_back(
          100.0f * static_cast<float>(i) + 0.01125f * static_cast<float>(k) + 2.0f, 1050.0f,
          1050.0f);
  // Outliers, one to a voxel.
  for (int k = 0; k < 300; ++k)
    c.points.emplace_back(100.0f * static_cast<float>(k % 40) + 50.0f,
                          100.0f * static_cast<float>(k / 40) + 50.0f,
                          2050.0f + 200.0f * static_cast<float>(k % 7));
  const VoxelResult r = voxelDownsample(c, {.leaf_mm = 100.0, .min_typical_share = 0.05});
  std::size_t ground = 0, face = 0, outliers = 0;
  for (const auto& p : r.cloud.points) {
    if (p.z() < 100.0f)
      ++ground;
    else if (p.z() < 1100.0f)
      ++face;
    else
      ++outliers;
  }
  EXPECT_EQ(ground, 10000u);
  EXPECT_EQ(face, 50u);
  EXPECT_EQ(outliers, 0u);
  EXPECT_EQ(r.dropped_points, 300u);
}

TEST(VoxelDownsampleTest, ThirtyMetresAtOneMillimetreReallyReduces) {
  // Three 30 m lines along the edges of a 30 m cube, 0.5 mm steps: two points in each
  // 1 mm voxel. The grid has ~2.7e13 cells, far beyond PCL's int32 index.
  Cloud c;
  const int steps = 60000;
  for (int i = 0; i < steps; ++i) {
    const float t = 0.5f * static_cast<float>(i);
    c.points.push_back({t, 0.f, 0.f});
    c.points.push_back({29999.75f, 29999.75f, t});
    c.points.push_back({0.f, t, 29999.75f});
  }
  const VoxelResult r = voxelDownsample(c, {.leaf_mm = 1.0, .threads = 2});
  ASSERT_EQ(r.cloud.size(), c.size() / 2);
  for (auto n : r.counts) ASSERT_EQ(n, 2u);
  // The voxel of the last point of the vertical line is at the very top of the grid.
  const LocalPoint top = r.cloud.points[r.point_voxel[c.size() - 2]];
  expectNear(top, {29999.75f, 29999.75f, 29999.25f}, 1e-2f);
  const LocalPoint far_x = r.cloud.points[r.point_voxel[c.size() - 3]];
  expectNear(far_x, {29999.25f, 0.f, 0.f}, 1e-2f);
}

TEST(VoxelDownsampleTest, RandomCloudMatchesAMapReferenceForAnyThreadCount) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-400.f, 400.f);
  Cloud c;
  c.points.resize(50000);
  for (auto& p : c.points) p = {u(rng), u(rng), 0.1f * u(rng)};
  const double leaf = 7.0;
  Eigen::Vector3f lo = c.points[0];
  for (const auto& p : c.points) lo = lo.cwiseMin(p);
  std::map<std::array<long, 3>, std::pair<Eigen::Vector3d, int>> ref;
  for (const auto& p : c.points) {
    std::array<long, 3> cell{};
    for (int a = 0; a < 3; ++a)
      cell[a] = static_cast<long>(std::floor((double(p[a]) - double(lo[a])) / leaf));
    auto& [sum, count] = ref[cell];
    if (count == 0) sum.setZero();
    sum += p.cast<double>();
    ++count;
  }
  const VoxelResult one = voxelDownsample(c, {.leaf_mm = leaf, .threads = 1});
  const VoxelResult two = voxelDownsample(c, {.leaf_mm = leaf, .threads = 2});
  ASSERT_EQ(one.cloud.size(), ref.size());
  EXPECT_EQ(one.cloud.points, two.cloud.points);
  EXPECT_EQ(one.point_voxel, two.point_voxel);
  for (std::size_t i = 0; i < c.size(); i += 97) {
    std::array<long, 3> cell{};
    for (int a = 0; a < 3; ++a)
      cell[a] = static_cast<long>(std::floor((double(c.points[i][a]) - double(lo[a])) / leaf));
    const auto& [sum, count] = ref.at(cell);
    const std::uint32_t v = one.point_voxel[i];
    EXPECT_EQ(one.counts[v], static_cast<std::uint32_t>(count));
    expectNear(one.cloud.points[v], (sum / count).cast<float>(), 1e-3f);
  }
}

TEST(VoxelDownsampleTest, InvalidInputThrowsNamingTheStage) {
  EXPECT_THROW((void)voxelDownsample(Cloud{}, {}), Error);
  EXPECT_THROW((void)voxelDownsample(threeVoxels(), {.leaf_mm = 0.0}), Error);
  Cloud nan = threeVoxels();
  nan.points[1].x() = std::numeric_limits<float>::quiet_NaN();
  try {
    (void)voxelDownsample(nan, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "preprocess.voxel");
  }
  EXPECT_THROW(
      (void)adaptiveVoxelDownsample(threeVoxels(), {.coarse_leaf_mm = 5, .fine_leaf_mm = 10}),
      Error);
}

// An L of two 1 m × 1 m plates meeting at a right-angled edge along y (x = 0, z = 0).
Cloud lShape(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1000.f);
  std::normal_distribution<float> noise(0.f, 0.5f);
  Cloud c;
  for (int i = 0; i < 200000; ++i) {
    c.points.push_back({u(rng), u(rng), noise(rng)});
    c.points.push_back({noise(rng), u(rng), u(rng)});
  }
  return c;
}

TEST(AdaptiveVoxelTest, KeepsMorePointsAtAnEdgeThanOnFlatPlate) {
  const Cloud c = lShape(17);
  const VoxelResult r = adaptiveVoxelDownsample(
      c, {.coarse_leaf_mm = 20.0, .fine_leaf_mm = 5.0, .k_neighbours = 16, .threads = 2});
  EXPECT_GT(r.refined_voxels, 0u);
  // Same-sized strips of the horizontal plate: along the edge and in the middle.
  std::size_t at_edge = 0, on_flat = 0;
  for (const auto& p : r.cloud.points) {
    if (std::abs(p.z()) > 5.f || p.y() < 100.f || p.y() > 900.f) continue;
    if (p.x() < 40.f) ++at_edge;
    if (p.x() > 480.f && p.x() < 520.f) ++on_flat;
  }
  EXPECT_GT(on_flat, 0u);
  EXPECT_GT(at_edge, 4 * on_flat);
  // Flat plate is still at the coarse leaf: 2 × 50 × 50 voxels of 20 mm, refined few.
  EXPECT_LT(r.cloud.size(), 2 * 50 * 50 * 3);
  ASSERT_EQ(r.point_voxel.size(), c.size());
  std::size_t total = 0;
  for (auto n : r.counts) total += n;
  EXPECT_EQ(total, c.size());
}

}  // namespace
}  // namespace towerscan::engine
