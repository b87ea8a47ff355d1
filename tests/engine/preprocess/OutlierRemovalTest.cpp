#include "engine/preprocess/OutlierRemoval.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace towerscan::engine {
namespace {

// A 10 × 10 grid at 1 mm (indices 0–99), two far strays (100, 101) and a pair of points
// 1 mm apart far from everything (102, 103).
Cloud gridWithStrays() {
  Cloud c;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) c.points.push_back({float(x), float(y), 0.f});
  c.points.push_back({50.f, 50.f, 50.f});
  c.points.push_back({-40.f, 20.f, 10.f});
  c.points.push_back({0.f, 100.f, 0.f});
  c.points.push_back({1.f, 100.f, 0.f});
  return c;
}

std::vector<std::uint32_t> range(std::uint32_t from, std::uint32_t to) {
  std::vector<std::uint32_t> v;
  for (auto i = from; i < to; ++i) v.push_back(i);
  return v;
}

TEST(RadiusOutlierTest, KeepsPointsWithEnoughNeighboursOnly) {
  const Cloud c = gridWithStrays();
  // Grid corners have exactly 3 others within 1.5 mm (1, 1, √2): kept at 3, not at 4.
  const OutlierResult three = radiusOutlierRemoval(c, {.radius_mm = 1.5, .min_neighbours = 3});
  EXPECT_EQ(three.kept, range(0, 100));
  EXPECT_NEAR(three.removed_fraction, 4.0 / 104.0, 1e-12);
  const OutlierResult four = radiusOutlierRemoval(c, {.radius_mm = 1.5, .min_neighbours = 4});
  EXPECT_EQ(four.kept.size(), 96u);
  EXPECT_FALSE(std::binary_search(four.kept.begin(), four.kept.end(), 0u));
  // The isolated pair survives a one-neighbour rule; the strays never do.
  const OutlierResult one =
      radiusOutlierRemoval(c, {.radius_mm = 1.0, .min_neighbours = 1, .threads = 2});
  EXPECT_EQ(one.kept.size(), 102u);
  EXPECT_TRUE(std::binary_search(one.kept.begin(), one.kept.end(), 102u));
  EXPECT_FALSE(std::binary_search(one.kept.begin(), one.kept.end(), 100u));
}

TEST(StatisticalOutlierTest, RemovesFarStraysAndKeepsTheGrid) {
  const Cloud c = gridWithStrays();
  const OutlierResult r =
      statisticalOutlierRemoval(c, {.k_neighbours = 4, .std_multiplier = 1.0, .threads = 2});
  std::vector<std::uint32_t> expected = range(0, 100);
  EXPECT_EQ(r.kept, expected);
  // The grid's worst mean distance is a corner's (1 + 1 + √2 + 2) / 4 ≈ 1.35 mm.
  EXPECT_GT(r.threshold_mm, 1.35);
}

TEST(StatisticalOutlierTest, SmallCloudIsKeptWithAWarning) {
  Cloud c;
  c.points = {{0, 0, 0}, {1, 0, 0}};
  const OutlierResult r = statisticalOutlierRemoval(c, {.k_neighbours = 4});
  EXPECT_EQ(r.kept.size(), 2u);
  EXPECT_FALSE(r.warnings.empty());
}

TEST(OutlierRemovalTest, InvalidParametersThrow) {
  EXPECT_THROW((void)statisticalOutlierRemoval(Cloud{}, {}), Error);
  EXPECT_THROW((void)statisticalOutlierRemoval(gridWithStrays(), {.k_neighbours = 0}), Error);
  EXPECT_THROW((void)radiusOutlierRemoval(gridWithStrays(), {.radius_mm = 0.0}), Error);
  EXPECT_THROW((void)radiusOutlierRemoval(Cloud{}, {}), Error);
}

}  // namespace
}  // namespace towerscan::engine
