#include "engine/assembly/AssemblyCheck.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace towerscan::engine {
namespace {

/// Site mode: these corners are in one common frame, compared as they lie.
AssemblyParams site() {
  AssemblyParams params;
  params.mode = PlacementMode::Site;
  return params;
}

/// A 12.6 × 8.4 m face far from the scan origin, corners in CornerName order.
FaceAnalysis face(const Eigen::Isometry3d& motion, double length = 12600.0, double width = 8400.0) {
  FaceAnalysis f;
  const Eigen::Vector3d origin(2.5e6, 1.1e6, 3e4);
  const std::array<Eigen::Vector3d, 4> plan = {
      Eigen::Vector3d(-length / 2, -width / 2, 0), Eigen::Vector3d(length / 2, -width / 2, 0),
      Eigen::Vector3d(length / 2, width / 2, 0), Eigen::Vector3d(-length / 2, width / 2, 0)};
  for (std::size_t c = 0; c < 4; ++c) f.corners[c].position_mm = origin + motion * plan[c];
  f.length_mm = length;
  f.width_mm = width;
  return f;
}

TEST(AssemblyCheck, KnownOffsetsGiveKnownErrors) {
  const FaceAnalysis upper = face(Eigen::Isometry3d::Identity());
  FaceAnalysis lower = upper;
  const std::array<Eigen::Vector3d, 4> offsets = {
      Eigen::Vector3d(3, 4, 0), Eigen::Vector3d(0, 0, 12), Eigen::Vector3d(-1, 2, -2),
      Eigen::Vector3d(0, 0, 0)};
  for (std::size_t c = 0; c < 4; ++c) lower.corners[c].position_mm += offsets[c];
  const AssemblyReport report = checkAssembly(upper, lower, site());
  const std::array<double, 4> expected = {5.0, 12.0, 3.0, 0.0};
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_NEAR(report.pairs[c].error_mm, expected[c], 1e-6);
    EXPECT_LT((report.pairs[c].delta_mm - offsets[c]).norm(), 1e-6);
    EXPECT_EQ(report.pairs[c].corner, kCornerNames[c]);
  }
  EXPECT_NEAR(report.max_error_mm, 12.0, 1e-6);
  EXPECT_NEAR(report.min_error_mm, 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(report.tolerance_mm, 10.0);
  EXPECT_FALSE(report.within_tolerance);
  // Not a rigid motion: something is left after the best fit.
  EXPECT_GT(report.best_fit.rms_mm, 1.0);
}

TEST(AssemblyCheck, WithinToleranceWhenEveryErrorIsSmall) {
  const FaceAnalysis upper = face(Eigen::Isometry3d::Identity());
  FaceAnalysis lower = upper;
  for (auto& c : lower.corners) c.position_mm += Eigen::Vector3d(6, 0, 0);
  AssemblyParams params = site();
  params.tolerance_mm = 6.5;
  const AssemblyReport report = checkAssembly(upper, lower, params);
  EXPECT_TRUE(report.within_tolerance);
  EXPECT_NEAR(report.max_error_mm, 6.0, 1e-6);
}

TEST(AssemblyCheck, PureRigidMotionLeavesNoResiduals) {
  const FaceAnalysis upper = face(Eigen::Isometry3d::Identity());
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate(Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d(0.1, 0.2, 1.0).normalized()));
  motion.pretranslate(Eigen::Vector3d(30.0, -20.0, 5.0));
  const FaceAnalysis lower = face(motion);
  const AssemblyReport report = checkAssembly(upper, lower, site());
  EXPECT_GT(report.max_error_mm, 20.0);
  for (const double r : report.best_fit.residuals_mm) EXPECT_LT(r, 1e-6);
  EXPECT_LT(report.best_fit.rms_mm, 1e-6);
  EXPECT_NEAR(report.best_fit.rotation_deg, 0.5, 1e-6);
  // The centroid of the corners sits on the face centre, moved by the translation only.
  EXPECT_LT((report.best_fit.translation_mm - Eigen::Vector3d(-30.0, 20.0, -5.0)).norm(), 1e-6);
}

TEST(AssemblyCheck, RefusesFacesOfDifferentSections) {
  const FaceAnalysis upper = face(Eigen::Isometry3d::Identity());
  const FaceAnalysis lower = face(Eigen::Isometry3d::Identity(), 12600.0, 5000.0);
  try {
    (void)checkAssembly(upper, lower, site());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "assembly");
    EXPECT_NE(e.message().find("same section"), std::string::npos);
  }
}

}  // namespace
}  // namespace towerscan::engine
