// The corrections of a leaning hand-built tower, applied to its faces: each corrected joint's
// lower face gets the shims (or the machining) as steel above its plane, the tower is built
// and erected again, and every joint and the top then pass, where the prediction said.
#include "engine/assembly/ErectionCorrections.h"
#include "engine/assembly/HeightPlane.h"
#include "engine/core/Error.h"
#include "tests/engine/assembly/TowerFixture.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using fixture::TowerSegmentDesign;

std::vector<TowerSegmentDesign> leaningDesign() {
  return {fixture::tilted(0.1e-3, -0.1e-3, 0.4e-3, 0.1e-3),
          fixture::tilted(-0.1e-3, 0.0, 0.3e-3, 0.2e-3),
          fixture::tilted(0.0, -0.2e-3, 0.6e-3, 0.3e-3),
          fixture::tilted(0.1e-3, 0.1e-3, -0.2e-3, 0.7e-3),
          fixture::tilted(0.0, 0.0, 0.1e-3, -0.1e-3),
          fixture::tilted(0.2e-3, 0.0, 0.0, 0.0)};
}

/// The plane through the corners raised by `raise_mm`, as a height field over the design plan.
std::function<double(const Eigen::Vector2d&)> raisedPlane(const std::array<double, 4>& raise_mm) {
  const auto corners = fixture::designCorners(fixture::DesignFace{});
  std::vector<Eigen::Vector3d> pts;
  for (std::size_t c = 0; c < 4; ++c) pts.emplace_back(corners[c].x(), corners[c].y(), raise_mm[c]);
  const Eigen::Vector3d plane = fitHeightPlane(pts);
  return [plane](const Eigen::Vector2d& p) {
    return plane.x() * p.x() + plane.y() * p.y() + plane.z();
  };
}

TEST(ErectionCorrections, AppliedToTheFacesEveryFailingJointThenPasses) {
  auto design = leaningDesign();
  const fixture::FixtureTower tower = fixture::buildTower(design, 60.0);
  const ErectionResult before = erectTower(tower.segments);
  std::size_t failing = 0;
  for (const auto& j : before.joints) failing += j.pass == false ? 1 : 0;
  ASSERT_GE(failing, 2U) << "the design must lean out of the funnel";
  ASSERT_FALSE(before.pass);

  const CorrectionResult fixes = correctTower(tower.segments, before);
  ASSERT_FALSE(fixes.corrections.empty());
  EXPECT_TRUE(fixes.pass);
  for (const JointCorrection& c : fixes.corrections) {
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_GE(c.shims_mm[k], 0.0);
      EXPECT_NEAR(c.shims_mm[k] * 10.0, std::round(c.shims_mm[k] * 10.0), 1e-9);
      EXPECT_NEAR(c.shims_mm[k] + c.machining_mm[k],
                  *std::max_element(c.shims_mm.begin(), c.shims_mm.end()), 1e-9);
    }
    EXPECT_EQ(c.method == "shims", c.shims_within_max);
    std::array<double, 4> raise = c.shims_mm;
    if (!c.shims_within_max)
      for (std::size_t k = 0; k < 4; ++k) raise[k] = -c.machining_mm[k];
    design[before.joints[c.joint].lower].upper_height = raisedPlane(raise);
  }

  const fixture::FixtureTower fixed = fixture::buildTower(design, 60.0);
  const ErectionResult after = erectTower(fixed.segments);
  for (std::size_t k = 0; k < after.joints.size(); ++k) {
    const ErectionJoint& j = after.joints[k];
    ASSERT_TRUE(j.pass.has_value());
    EXPECT_TRUE(*j.pass) << "joint " << k << " offset " << j.at->axis_offset_mm.norm() << " limit "
                         << j.at->limit_mm;
    EXPECT_NEAR(j.at->axis_offset_mm.x(), fixes.joints[k].at->axis_offset_mm.x(), 0.1);
    EXPECT_NEAR(j.at->axis_offset_mm.y(), fixes.joints[k].at->axis_offset_mm.y(), 0.1);
  }
  ASSERT_TRUE(after.top.has_value());
  EXPECT_TRUE(after.pass);
  EXPECT_NEAR(after.top->point.axis_offset_mm.x(), fixes.top->point.axis_offset_mm.x(), 0.1);
  EXPECT_NEAR(after.top->point.axis_offset_mm.y(), fixes.top->point.axis_offset_mm.y(), 0.1);
}

TEST(ErectionCorrections, ASmallMaximumShimTurnsTheFixIntoMachining) {
  const fixture::FixtureTower tower = fixture::buildTower(leaningDesign(), 60.0);
  const ErectionResult before = erectTower(tower.segments);
  CorrectionParams params;
  params.max_shim_mm = 0.5;
  const CorrectionResult fixes = correctTower(tower.segments, before, params);
  ASSERT_FALSE(fixes.corrections.empty());
  for (const JointCorrection& c : fixes.corrections) {
    const double thickest = *std::max_element(c.shims_mm.begin(), c.shims_mm.end());
    EXPECT_EQ(c.method, thickest > 0.5 ? "re-machining" : "shims");
  }
  params.shim_resolution_mm = 0.0;
  EXPECT_THROW((void)correctTower(tower.segments, before, params), Error);
}

TEST(ErectionCorrections, APlumbTowerNeedsNone) {
  const fixture::FixtureTower tower = fixture::buildTower(std::vector<TowerSegmentDesign>(4), 60.0);
  const ErectionResult before = erectTower(tower.segments);
  const CorrectionResult fixes = correctTower(tower.segments, before);
  EXPECT_TRUE(fixes.corrections.empty());
  EXPECT_TRUE(fixes.pass);
}

}  // namespace
}  // namespace towerscan::engine
