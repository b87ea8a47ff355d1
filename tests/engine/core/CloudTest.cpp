#include "engine/core/Cloud.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

TEST(CloudTest, BoundsAreInTheScanFrameFarFromTheOrigin) {
  Cloud cloud;
  cloud.origin_mm = {2.5e6, 1.1e6, 3.0e4};
  cloud.points = {{0.f, 0.f, 0.f}, {12600.f, -8400.f, 6000.f}, {0.25f, 0.5f, 0.75f}};
  const Bounds b = boundsOf(cloud);
  EXPECT_DOUBLE_EQ(b.min_mm.x(), 2.5e6);
  EXPECT_DOUBLE_EQ(b.min_mm.y(), 1.1e6 - 8400.0);
  EXPECT_DOUBLE_EQ(b.max_mm.z(), 3.0e4 + 6000.0);
  EXPECT_NEAR(cloud.world(2).x(), 2.5e6 + 0.25, 1e-9);
}

TEST(CloudTest, SelectPointsKeepsOriginAndStations) {
  Cloud cloud;
  cloud.origin_mm = {1.0, 2.0, 3.0};
  cloud.points = {{0.f, 0.f, 0.f}, {1.f, 1.f, 1.f}, {2.f, 2.f, 2.f}};
  cloud.station = {0, 1, 2};
  const Cloud picked = selectPoints(cloud, {2, 0});
  ASSERT_EQ(picked.size(), 2u);
  EXPECT_EQ(picked.points[0], LocalPoint(2.f, 2.f, 2.f));
  EXPECT_EQ(picked.station, (std::vector<std::uint16_t>{2, 0}));
  EXPECT_EQ(picked.origin_mm, cloud.origin_mm);
}

}  // namespace
}  // namespace towerscan::engine
