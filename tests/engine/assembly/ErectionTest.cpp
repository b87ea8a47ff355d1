// The erection against a hand-built tower whose world poses are known (TowerFixture.h): the
// chained poses, the axis offsets, leans and verdicts, and a missing segment breaking the chain.
#include "engine/assembly/Erection.h"
#include "engine/core/Error.h"
#include "tests/engine/assembly/TowerFixture.h"

#include <gtest/gtest.h>

#include <cmath>

namespace towerscan::engine {
namespace {

using fixture::TowerSegmentDesign;

std::vector<TowerSegmentDesign> leaningDesign() {
  // Perpendicularity errors of 0.1–0.6 mrad in varied directions.
  return {
      fixture::tilted(0.2e-3, -0.1e-3, 0.4e-3, 0.1e-3),
      fixture::tilted(-0.1e-3, 0.0, 0.3e-3, 0.2e-3), fixture::tilted(0.0, -0.2e-3, 0.5e-3, 0.3e-3),
      fixture::tilted(0.1e-3, 0.1e-3, -0.2e-3, 0.6e-3), fixture::tilted(0.0, 0.0, 0.1e-3, -0.1e-3)};
}

double leanMrad(const Eigen::Vector3d& axis) {
  return 1e3 * std::atan2(axis.head<2>().norm(), axis.z());
}

TEST(Erection, ChainsTheSeatedJointsIntoTheWorldTower) {
  const auto design = leaningDesign();
  const fixture::FixtureTower tower = fixture::buildTower(design);
  const ErectionResult r = erectTower(tower.segments);
  ASSERT_EQ(r.joints.size(), design.size() - 1);
  double height = 0.0;
  for (std::size_t k = 0; k + 1 < design.size(); ++k) {
    const ErectionJoint& j = r.joints[k];
    ASSERT_TRUE(j.broken.empty()) << j.broken;
    ASSERT_TRUE(j.at.has_value());
    const Eigen::Vector3d at = tower.world[k] * Eigen::Vector3d(0.0, 0.0, design[k].height_mm);
    height += design[k].height_mm;
    EXPECT_NEAR(j.at->height_mm, at.z(), 0.01);
    EXPECT_NEAR(j.at->axis_offset_mm.x(), at.x(), 0.01) << "joint " << k;
    EXPECT_NEAR(j.at->axis_offset_mm.y(), at.y(), 0.01) << "joint " << k;
    const Eigen::Vector3d axis = tower.world[k + 1].linear() * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(j.at->lean_mrad, leanMrad(axis), 1e-3);
    EXPECT_NEAR(j.at->lean_xy_mrad.x(), 1e3 * axis.x() / axis.z(), 1e-3);
    EXPECT_NEAR(j.at->limit_mm, height / 4000.0, 0.01);
    EXPECT_EQ(j.at->vertical_pass, std::hypot(at.x(), at.y()) <= height / 4000.0);
    const Eigen::Vector3d below = tower.world[k].linear() * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(j.joint_lean_mrad, 1e3 * std::acos(std::min(1.0, below.dot(axis))), 1e-3);
    EXPECT_LT(j.max_corner_step_mm, 0.01);
    ASSERT_TRUE(j.contact_ratio.has_value());
    EXPECT_DOUBLE_EQ(*j.contact_ratio, 1.0);
  }
  ASSERT_TRUE(r.top.has_value());
  const Eigen::Vector3d top = tower.world.back() * Eigen::Vector3d(0.0, 0.0, 6000.0);
  EXPECT_NEAR(r.top->point.axis_offset_mm.x(), top.x(), 0.01);
  EXPECT_NEAR(r.top->point.axis_offset_mm.y(), top.y(), 0.01);
  EXPECT_NEAR(r.top->point.height_mm, top.z(), 0.01);
  // The leans add up: the top is well away from the vertical, beyond H/4000.
  EXPECT_GT(top.head<2>().norm(), 30000.0 / 4000.0);
  EXPECT_FALSE(r.top->point.vertical_pass);
  EXPECT_FALSE(r.pass);
}

TEST(Erection, APlumbTowerPassesAndAFixedBoundIsUsedWhenSet) {
  const fixture::FixtureTower tower = fixture::buildTower(std::vector<TowerSegmentDesign>(4), 60.0);
  ErectionParams params;
  const ErectionResult r = erectTower(tower.segments, params);
  ASSERT_TRUE(r.top.has_value());
  EXPECT_NEAR(r.top->point.axis_offset_mm.norm(), 0.0, 0.01);
  EXPECT_NEAR(r.top->point.limit_mm, 24000.0 / 4000.0, 0.01);
  EXPECT_TRUE(r.pass);
  params.tolerances.verticality_mm = 2.5;
  params.tolerances.min_contact_ratio = 1.0;
  const ErectionResult fixed = erectTower(tower.segments, params);
  EXPECT_DOUBLE_EQ(fixed.top->point.limit_mm, 2.5);
  EXPECT_TRUE(fixed.pass);
}

TEST(Erection, AMissingSegmentBreaksTheChainAboveIt) {
  fixture::FixtureTower tower = fixture::buildTower(leaningDesign(), 60.0);
  tower.segments[2].analysis = nullptr;
  tower.segments[2].problem = "its analysis failed";
  const ErectionResult r = erectTower(tower.segments);
  ASSERT_EQ(r.joints.size(), 4U);
  EXPECT_TRUE(r.joints[0].broken.empty());
  EXPECT_TRUE(r.joints[0].at.has_value());
  EXPECT_NE(r.joints[1].broken.find("its analysis failed"), std::string::npos);
  EXPECT_NE(r.joints[2].broken.find("missing"), std::string::npos);
  // Joint 3 seats segment 5 on segment 4: measured on its own, but it has no tower place.
  EXPECT_TRUE(r.joints[3].broken.empty());
  EXPECT_TRUE(r.joints[3].step_pass.has_value());
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_FALSE(r.joints[k].at.has_value()) << k;
    EXPECT_FALSE(r.joints[k].pass.has_value()) << k;
  }
  for (std::size_t s = 2; s < 5; ++s) EXPECT_FALSE(r.poses[s].has_value()) << s;
  EXPECT_FALSE(r.top.has_value());
  EXPECT_FALSE(r.pass);
  EXPECT_FALSE(r.warnings.empty());
}

TEST(Erection, AGapInTheOrderBreaksTheChain) {
  fixture::FixtureTower tower = fixture::buildTower(std::vector<TowerSegmentDesign>(3), 60.0);
  tower.segments[2].order = 5;
  const ErectionResult r = erectTower(tower.segments);
  EXPECT_TRUE(r.joints[0].at.has_value());
  EXPECT_NE(r.joints[1].broken.find("order 3 to 4 are missing"), std::string::npos);
  EXPECT_FALSE(r.top.has_value());
  EXPECT_FALSE(r.pass);
}

TEST(Erection, RefusesSegmentsOutOfOrderAndBadTolerances) {
  fixture::FixtureTower tower = fixture::buildTower(std::vector<TowerSegmentDesign>(2), 60.0);
  ErectionParams params;
  params.tolerances.min_contact_ratio = 1.5;
  EXPECT_THROW((void)erectTower(tower.segments, params), Error);
  std::swap(tower.segments[0].order, tower.segments[1].order);
  EXPECT_THROW((void)erectTower(tower.segments), Error);
  EXPECT_THROW((void)erectTower({tower.segments[0]}), Error);
}

}  // namespace
}  // namespace towerscan::engine
