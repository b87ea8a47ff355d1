#include "engine/core/CloudMotion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace towerscan::engine {
namespace {

TEST(CloudMotion, AQuarterTurnAndAShiftMoveEveryPointAndKeepTheStations) {
  Cloud cloud;
  cloud.origin_mm = {1000.0, 0.0, 0.0};
  cloud.points = {{0.f, 0.f, 0.f}, {10.f, 0.f, 5.f}};
  cloud.station = {0, 1};
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate(Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitZ()));
  motion.pretranslate(Eigen::Vector3d(0.0, 0.0, 7.0));
  const Cloud out = moved(cloud, motion);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out.station, cloud.station);
  // (1000, 0, 0) turns to (0, 1000, 0), then rises by 7; (1010, 0, 5) to (0, 1010, 12).
  EXPECT_NEAR((out.world(0) - Eigen::Vector3d(0.0, 1000.0, 7.0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((out.world(1) - Eigen::Vector3d(0.0, 1010.0, 12.0)).norm(), 0.0, 1e-5);
}

TEST(CloudMotion, RandomMotionsFarFromTheOriginAgreeWithMovingEachWorldPoint) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_real_distribution<double> far(-5e6, 5e6);
  std::uniform_real_distribution<float> local(-2e4F, 2e4F);
  for (int trial = 0; trial < 20; ++trial) {
    Cloud cloud;
    cloud.origin_mm = {far(rng), far(rng), far(rng)};
    for (int i = 0; i < 50; ++i) cloud.points.emplace_back(local(rng), local(rng), local(rng));
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.rotate(
        Eigen::AngleAxisd(angle(rng), Eigen::Vector3d(far(rng), far(rng), far(rng)).normalized()));
    motion.pretranslate(Eigen::Vector3d(far(rng), far(rng), far(rng)));
    const Cloud out = moved(cloud, motion);
    ASSERT_EQ(out.size(), cloud.size());
    EXPECT_TRUE(out.station.empty());
    // Float points of up to 20 m resolve about 0.002 mm; the reference is all double.
    for (std::size_t i = 0; i < cloud.size(); ++i)
      EXPECT_NEAR((out.world(i) - motion * cloud.world(i)).norm(), 0.0, 0.01) << trial << " " << i;
  }
}

}  // namespace
}  // namespace towerscan::engine
