// The real public scans (tests/data/real): the largest planes of a boxes-on-a-table
// scan and a room scan give closed, consistently oriented contours by every method.

#include "engine/contours/AlphaShape.h"
#include "engine/contours/RasterContour.h"
#include "engine/io/ScanReader.h"
#include "engine/planes/PlaneSegmentation.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace towerscan::engine {
namespace {

/// The points of the scan's largest plane in a plan frame on that plane.
std::vector<Eigen::Vector2d> largestPlanePlan(const std::string& file) {
  const ScanData scan = readScan(testing::realDataDir() / file, {.units = Units::Metres});
  PlaneSegmentationParams params;
  params.distance_threshold_mm = 10.0;
  params.max_planes = 3;
  const PlaneSegmentationResult planes = segmentPlanes(scan.cloud, params);
  EXPECT_FALSE(planes.planes.empty());
  if (planes.planes.empty()) return {};
  const DetectedPlane& largest = planes.planes.front();
  FaceFrame frame;
  frame.origin_mm = largest.plane.point_mm;
  frame.z_axis = largest.plane.normal;
  frame.x_axis = largest.plane.normal.unitOrthogonal();
  frame.y_axis = frame.z_axis.cross(frame.x_axis);
  std::vector<Eigen::Vector2d> plan;
  plan.reserve(largest.inliers.size());
  for (const std::uint32_t i : largest.inliers) plan.push_back(frame.toPlan(scan.cloud.world(i)));
  return plan;
}

void expectClosedRings(const ContourResult& result) {
  SCOPED_TRACE(result.method);
  ASSERT_FALSE(result.rings.empty());
  EXPECT_TRUE(result.rings.front().is_outer);
  EXPECT_FALSE(result.boundary_points_mm.empty());
  EXPECT_GT(result.outer_length_mm, 0.0);
  for (const Ring& ring : result.rings) {
    ASSERT_GE(ring.vertices_mm.size(), 3u);
    // Closed and oriented: outer rings enclose positive area, holes negative.
    EXPECT_EQ(signedArea(ring) > 0.0, ring.is_outer);
    EXPECT_NE(ring.vertices_mm.front(), ring.vertices_mm.back());
  }
}

class RealScanContourTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RealScanContourTest, LargestPlaneHasClosedContoursByEveryMethod) {
  const std::vector<Eigen::Vector2d> plan = largestPlanePlan(GetParam());
  ASSERT_GT(plan.size(), 1000u);
  expectClosedRings(rasterContour(plan, {}));
  // α relative to the scan's own spacing: these depth-camera scans are 2–10 mm apart.
  const double spacing = estimateSpacing(plan);
  expectClosedRings(alphaShapeContour(plan, {.alpha_mm = 4.0 * spacing}));
  expectClosedRings(multiscaleAlphaContour(
      plan, {.alphas_mm = {2.0 * spacing, 4.0 * spacing, 8.0 * spacing}, .delta_mm = 0.0}));
}

INSTANTIATE_TEST_SUITE_P(Scans, RealScanContourTest,
                         ::testing::Values("mOSD_learn5_boxes.pcd", "pcl_room_scan1.pcd"));

}  // namespace
}  // namespace towerscan::engine
