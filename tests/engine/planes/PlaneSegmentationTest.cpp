#include "engine/planes/PlaneSegmentation.h"

#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

namespace towerscan::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) / kDeg;
}

// Points on a square patch of the plane through `centre` with normal `n`, scan frame.
void addPatch(Cloud& cloud, const Eigen::Vector3d& centre, const Eigen::Vector3d& n, double half_u,
              double half_v, std::size_t count, double noise_mm, std::mt19937_64& rng) {
  const Eigen::Vector3d u = n.unitOrthogonal();
  const Eigen::Vector3d v = n.cross(u).normalized();
  std::uniform_real_distribution<double> su(-half_u, half_u), sv(-half_v, half_v);
  std::normal_distribution<double> noise(0.0, noise_mm);
  for (std::size_t k = 0; k < count; ++k)
    cloud.points.push_back(cloud.local(centre + su(rng) * u + sv(rng) * v + noise(rng) * n));
}

void addOutliers(Cloud& cloud, const Eigen::Vector3d& centre, double half, std::size_t count,
                 std::mt19937_64& rng) {
  std::uniform_real_distribution<double> s(-half, half);
  for (std::size_t k = 0; k < count; ++k)
    cloud.points.push_back(cloud.local(centre + Eigen::Vector3d(s(rng), s(rng), s(rng))));
}

TEST(RansacIterations, FollowsTheFormula) {
  // log(0.01) / log(1 − 0.5³) = 34.5
  EXPECT_EQ(ransacIterations(0.99, 0.5), 35u);
  // log(0.01) / log(1 − 0.85³) = 4.84
  EXPECT_EQ(ransacIterations(0.99, 0.85), 5u);
  // log(0.05) / log(1 − 0.1³) = 2994.2
  EXPECT_EQ(ransacIterations(0.95, 0.1), 2995u);
  EXPECT_EQ(ransacIterations(0.99, 1.0), 1u);
  EXPECT_GT(ransacIterations(0.99, 0.01), ransacIterations(0.99, 0.02));
}

TEST(FitPlanePca, RecoversAnExactPlane) {
  Cloud cloud;
  cloud.origin_mm = {1e6, -2e6, 3e4};
  std::mt19937_64 rng(7);
  const Eigen::Vector3d n = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d c = cloud.origin_mm + Eigen::Vector3d(100, -50, 20);
  addPatch(cloud, c, n, 500, 300, 1000, 0.0, rng);
  std::vector<std::uint32_t> all(cloud.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const Plane p = fitPlanePca(cloud, all);
  EXPECT_LT(angleDeg(p.normal, n), 1e-3);
  EXPECT_NEAR(p.signedDistance(c), 0.0, 1e-3);
  EXPECT_LT(p.rms_mm, 1e-3);
  EXPECT_EQ(p.inliers, 1000u);
  EXPECT_THROW((void)fitPlanePca(cloud, {0, 1}), Error);
}

TEST(SegmentPlanes, FindsAPlaneThroughNoiseAndOutliers) {
  Cloud cloud;
  cloud.origin_mm = {2.5e6, 1.1e6, 3e4};
  std::mt19937_64 rng(11);
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const Eigen::Vector3d c = cloud.origin_mm + Eigen::Vector3d(40, 70, 1200);
  addPatch(cloud, c, n, 1000, 1000, 20000, 1.0, rng);
  addOutliers(cloud, c, 1000, 3000, rng);

  PlaneSegmentationParams params;
  params.distance_threshold_mm = 4.0;
  params.seed = 3;
  const auto r = segmentPlanes(cloud, params);
  ASSERT_EQ(r.planes.size(), 1u);
  const auto& p = r.planes[0];
  EXPECT_LT(angleDeg(p.plane.normal, n), 0.05);
  EXPECT_NEAR(p.plane.signedDistance(c), 0.0, 0.1);
  EXPECT_NEAR(p.plane.rms_mm, 1.0, 0.15);
  // ±4σ holds all but 0.006 % of the noise; outliers near the plane add ~0.4 %.
  EXPECT_GE(p.inliers.size(), 19900u);
  EXPECT_LE(p.inliers.size(), 20200u);
  EXPECT_EQ(p.inliers.size() + r.unassigned, cloud.size());
  EXPECT_GT(r.iterations, 0u);

  const auto again = segmentPlanes(cloud, params);
  ASSERT_EQ(again.planes.size(), 1u);
  EXPECT_EQ(again.planes[0].inliers, p.inliers);
}

TEST(SegmentPlanes, SeparatesThreeOrthogonalPlanes) {
  Cloud cloud;
  std::mt19937_64 rng(5);
  addPatch(cloud, {0, 0, 0}, Eigen::Vector3d::UnitZ(), 1500, 1500, 9000, 0.5, rng);
  addPatch(cloud, {1500, 0, 1000}, Eigen::Vector3d::UnitX(), 1500, 1000, 6000, 0.5, rng);
  addPatch(cloud, {0, 1500, 1000}, Eigen::Vector3d::UnitY(), 1000, 1500, 4000, 0.5, rng);
  PlaneSegmentationParams params;
  params.threads = 2;
  const auto r = segmentPlanes(cloud, params);
  ASSERT_EQ(r.planes.size(), 3u);
  EXPECT_LT(angleDeg(r.planes[0].plane.normal, Eigen::Vector3d::UnitZ()), 0.1);
  EXPECT_LT(angleDeg(r.planes[1].plane.normal, Eigen::Vector3d::UnitX()), 0.1);
  EXPECT_LT(angleDeg(r.planes[2].plane.normal, Eigen::Vector3d::UnitY()), 0.1);
  // Points near the intersection lines go to the plane found first; all are assigned.
  EXPECT_GE(r.planes[2].inliers.size(), 3900u);
  EXPECT_LE(r.unassigned, 10u);
}

// Two planes hand-built as if RANSAC had split them: A on z = 0, B a 1 m strip hinged
// on A's edge. B's points all lie within d_th = 5 mm of A when B is narrow enough.
PlaneSegmentationResult hinged(double angle_deg, double strip_mm, Cloud& cloud) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> s(0.0, 1000.0), w(0.0, strip_mm);
  std::normal_distribution<double> noise(0.0, 0.05);
  PlaneSegmentationResult r;
  r.planes.resize(2);
  for (std::uint32_t k = 0; k < 4000; ++k) {
    cloud.points.emplace_back(static_cast<float>(s(rng)), static_cast<float>(s(rng)),
                              static_cast<float>(noise(rng)));
    r.planes[0].inliers.push_back(k);
  }
  const double t = angle_deg * kDeg;
  for (std::uint32_t k = 0; k < 600; ++k) {
    const double along = w(rng);
    cloud.points.emplace_back(static_cast<float>(1000.0 + along * std::cos(t)),
                              static_cast<float>(s(rng)),
                              static_cast<float>(along * std::sin(t) + noise(rng)));
    r.planes[1].inliers.push_back(4000 + k);
  }
  return r;
}

TEST(OptimizePlanes, MergesPlanesTenDegreesApart) {
  Cloud cloud;
  auto r = hinged(10.0, 25.0, cloud);  // B rises at most 4.3 mm above A
  PlaneSegmentationParams params;
  params.min_points = 500;
  optimizePlanes(cloud, params, r);
  ASSERT_EQ(r.planes.size(), 1u);
  EXPECT_EQ(r.merged, 1u);
  EXPECT_EQ(r.planes[0].inliers.size(), 4600u);
  EXPECT_LT(angleDeg(r.planes[0].plane.normal, Eigen::Vector3d::UnitZ()), 0.5);
}

TEST(OptimizePlanes, KeepsPlanesThirtyDegreesApart) {
  Cloud cloud;
  auto r = hinged(30.0, 8.0, cloud);  // B rises at most 4 mm: only the angle keeps it apart
  PlaneSegmentationParams params;
  params.min_points = 500;
  optimizePlanes(cloud, params, r);
  ASSERT_EQ(r.planes.size(), 2u);
  EXPECT_EQ(r.merged, 0u);
  EXPECT_LT(angleDeg(r.planes[1].plane.normal, Eigen::Vector3d(-0.5, 0, std::sqrt(0.75))), 0.5);
}

TEST(OptimizePlanes, RequiresTheNinetyPercentRule) {
  Cloud cloud;
  auto r = hinged(10.0, 80.0, cloud);  // B rises up to 14 mm: most of it beyond d_th
  PlaneSegmentationParams params;
  params.min_points = 500;
  optimizePlanes(cloud, params, r);
  EXPECT_EQ(r.planes.size(), 2u);
}

TEST(SegmentPlanes, RemovesTinyPlanes) {
  Cloud cloud;
  std::mt19937_64 rng(13);
  addPatch(cloud, {0, 0, 0}, Eigen::Vector3d::UnitZ(), 1000, 1000, 5000, 0.5, rng);
  addPatch(cloud, {3000, 0, 500}, Eigen::Vector3d::UnitX(), 100, 100, 300, 0.5, rng);
  addPatch(cloud, {0, 3000, 500}, Eigen::Vector3d::UnitY(), 100, 100, 300, 0.5, rng);
  PlaneSegmentationParams params;
  params.min_points = 500;
  params.min_candidate_points = 50;
  const auto r = segmentPlanes(cloud, params);
  ASSERT_EQ(r.planes.size(), 1u);
  EXPECT_LT(angleDeg(r.planes[0].plane.normal, Eigen::Vector3d::UnitZ()), 0.1);
  EXPECT_EQ(r.removed, 1u);  // one patch extracted, then removed; the last one never reached
  EXPECT_EQ(r.unassigned, 600u);
}

TEST(SegmentPlanes, WarnsWhenNothingIsPlanar) {
  Cloud cloud;
  std::mt19937_64 rng(17);
  // About 10 of these lie within ±5 mm of any plane through the cube.
  addOutliers(cloud, {0, 0, 0}, 1000, 2000, rng);
  const auto r = segmentPlanes(cloud, PlaneSegmentationParams{});
  EXPECT_TRUE(r.planes.empty());
  EXPECT_EQ(r.unassigned, 2000u);
  EXPECT_FALSE(r.warnings.empty());
}

TEST(SegmentPlanes, RejectsBadInput) {
  EXPECT_THROW((void)segmentPlanes(Cloud{}, PlaneSegmentationParams{}), Error);
  Cloud cloud;
  cloud.points.assign(10, LocalPoint(1, 2, 3));
  PlaneSegmentationParams bad;
  bad.distance_threshold_mm = 0.0;
  EXPECT_THROW((void)segmentPlanes(cloud, bad), Error);
  bad = {};
  bad.confidence = 1.0;
  EXPECT_THROW((void)segmentPlanes(cloud, bad), Error);
}

// A real Kinect-type scan of boxes on a table (metres, mm-level noise): the table and the
// boxes' faces come out as separate, disjoint planes.
TEST(SegmentPlanes, RealScanOfBoxesOnATable) {
  const auto path = testing::realDataDir() / "mOSD_learn5_boxes.pcd";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  ReadParams read;
  read.units = Units::Metres;
  const Cloud cloud = readScan(path, read).cloud;
  PlaneSegmentationParams params;
  params.min_points = 2000;
  const auto r = segmentPlanes(cloud, params);
  ASSERT_GE(r.planes.size(), 4u);
  EXPECT_GT(r.planes[0].inliers.size(), cloud.size() / 2);  // the table
  std::vector<std::uint8_t> seen(cloud.size(), 0);
  std::size_t assigned = 0;
  for (const auto& p : r.planes) {
    EXPECT_NEAR(p.plane.normal.norm(), 1.0, 1e-9);
    EXPECT_LT(p.plane.rms_mm, params.distance_threshold_mm / 2);
    EXPECT_EQ(p.plane.inliers, p.inliers.size());
    for (const auto i : p.inliers) {
      EXPECT_EQ(seen[i], 0);
      seen[i] = 1;
    }
    assigned += p.inliers.size();
  }
  EXPECT_EQ(assigned + r.unassigned, cloud.size());
  // Box faces stand on the table: some plane is within 10° of perpendicular to it.
  bool upright = false;
  for (std::size_t k = 1; k < r.planes.size(); ++k)
    upright = upright || std::abs(r.planes[k].plane.normal.dot(r.planes[0].plane.normal)) < 0.17;
  EXPECT_TRUE(upright);
}

}  // namespace
}  // namespace towerscan::engine
