#include "engine/contours/Contour.h"

#include "tests/engine/contours/FaceFixtures.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

TEST(ContourTest, FinishOrientsAndSortsOuterRingsFirstLargestFirst) {
  ContourResult result;
  result.rings = {fixtures::rectangle(10, 10, false, {20, 20}), fixtures::rectangle(5, 5),
                  fixtures::rectangle(100, 80, true, {0, 0}), fixtures::rectangle(30, 30, false)};
  // Wrong orientations on purpose: finishContour follows is_outer.
  std::reverse(result.rings[1].vertices_mm.begin(), result.rings[1].vertices_mm.end());
  std::reverse(result.rings[3].vertices_mm.begin(), result.rings[3].vertices_mm.end());
  result.boundary_points_mm = {{0, 0}, {1, 1}};
  finishContour(result);
  ASSERT_EQ(result.rings.size(), 4u);
  EXPECT_DOUBLE_EQ(signedArea(result.rings[0]), 8000.0);
  EXPECT_DOUBLE_EQ(signedArea(result.rings[1]), 25.0);
  EXPECT_DOUBLE_EQ(signedArea(result.rings[2]), -900.0);
  EXPECT_DOUBLE_EQ(signedArea(result.rings[3]), -100.0);
  EXPECT_DOUBLE_EQ(result.outer_length_mm, 360.0);
  EXPECT_EQ(result.boundary_point_count, 2u);
}

TEST(ContourTest, OuterBoundaryPointsLeaveOutHolesAndIslands) {
  ContourResult result;
  result.rings = {fixtures::rectangle(1000, 600), fixtures::rectangle(800, 400, false, {100, 100}),
                  fixtures::rectangle(10, 10, true, {2000, 0})};
  finishContour(result);
  result.boundary_points_mm = {{500, -0.5}, {1000.4, 300}, {500, 100.2}, {2005, 0}, {0.2, 599}};
  const auto outer = outerBoundaryPoints(result);
  ASSERT_EQ(outer.size(), 3u);
  EXPECT_EQ(outer[0], Eigen::Vector2d(500, -0.5));
  EXPECT_EQ(outer[1], Eigen::Vector2d(1000.4, 300));
  EXPECT_EQ(outer[2], Eigen::Vector2d(0.2, 599));
  EXPECT_TRUE(outerBoundaryPoints(ContourResult{}).empty());
}

}  // namespace
}  // namespace towerscan::engine
