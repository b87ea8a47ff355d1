// leafForVoxelBudget and VoxelParams::min_typical_share (engine/preprocess/VoxelDownsample).
#include "engine/core/Error.h"
#include "engine/preprocess/VoxelDownsample.h"

#include <gtest/gtest.h>

#include <random>

namespace towerscan::engine {
namespace {

// A w × w mm square in z = 0 with `points` uniform points, and `outliers` uniform points in
// the w × w × w cube above it.
Cloud squareWithOutliers(std::size_t points, std::size_t outliers, float w, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, w);
  Cloud c;
  c.origin_mm = {2.5e6, 1.1e6, 3.0e4};
  for (std::size_t i = 0; i < points; ++i) c.points.emplace_back(u(rng), u(rng), 0.0f);
  for (std::size_t i = 0; i < outliers; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  return c;
}

TEST(LeafBudgetTest, LeafFillsTheBudgetWithTheSurfaceArea) {
  // 10 m square: 1e8 mm², so 10,000 voxels of 100 mm; outliers must not count.
  const Cloud c = squareWithOutliers(1'000'000, 60'000, 10000.0f, 3);
  const LeafChoice choice = leafForVoxelBudget(c, {.min_leaf_mm = 20.0, .max_voxels = 10000});
  EXPECT_NEAR(choice.surface_area_mm2, 1e8, 0.2e8);
  EXPECT_NEAR(choice.leaf_mm, 100.0, 12.0);
  const VoxelResult v = voxelDownsample(c, {.leaf_mm = choice.leaf_mm, .min_typical_share = 0.05});
  EXPECT_NEAR(static_cast<double>(v.cloud.size()), 10000.0, 2500.0);
}

TEST(LeafBudgetTest, TheLeafDoesNotDependOnThePointCount) {
  const LeafBudgetParams p{.min_leaf_mm = 20.0, .max_voxels = 10000};
  const double sparse = leafForVoxelBudget(squareWithOutliers(300'000, 0, 10000.0f, 4), p).leaf_mm;
  const double dense = leafForVoxelBudget(squareWithOutliers(3'000'000, 0, 10000.0f, 5), p).leaf_mm;
  EXPECT_NEAR(sparse, dense, 0.1 * dense);
}

TEST(LeafBudgetTest, FewPointsKeepTheFinestLeaf) {
  const Cloud c = squareWithOutliers(5000, 0, 10000.0f, 6);
  EXPECT_EQ(leafForVoxelBudget(c, {.min_leaf_mm = 20.0, .max_voxels = 10000}).leaf_mm, 20.0);
  // A small square needs no coarser leaf than the finest either.
  const Cloud small = squareWithOutliers(200'000, 0, 1000.0f, 7);
  EXPECT_EQ(leafForVoxelBudget(small, {.min_leaf_mm = 20.0, .max_voxels = 10000}).leaf_mm, 20.0);
}

TEST(LeafBudgetTest, BadInputThrows) {
  EXPECT_THROW((void)leafForVoxelBudget(Cloud{}, {}), Error);
  const Cloud c = squareWithOutliers(100, 0, 100.0f, 8);
  EXPECT_THROW((void)leafForVoxelBudget(c, {.min_leaf_mm = 0.0}), Error);
  EXPECT_THROW((void)leafForVoxelBudget(c, {.max_voxels = 0}), Error);
}

TEST(LeafBudgetTest, TypicalShareDropsOutlierVoxelsOnly) {
  // 200 mm voxels: the square's hold ~400 points each, the outliers' about one.
  const Cloud c = squareWithOutliers(1'000'000, 100'000, 10000.0f, 9);
  const VoxelResult all = voxelDownsample(c, {.leaf_mm = 200.0});
  const VoxelResult kept = voxelDownsample(c, {.leaf_mm = 200.0, .min_typical_share = 0.05});
  EXPECT_GT(all.cloud.size(), 50000u);
  EXPECT_EQ(kept.cloud.size(), 2500u);  // 50 × 50 voxels of the square
  for (const auto& p : kept.cloud.points) EXPECT_LT(p.z(), 200.0f);
  EXPECT_GT(kept.dropped_points, 90'000u);
}

}  // namespace
}  // namespace towerscan::engine
