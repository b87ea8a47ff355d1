#include "engine/core/Polygon2d.h"

#include "engine/core/Geometry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace towerscan::engine {
namespace {

using P = Eigen::Vector2d;

TEST(Polygon2d, HullOfASquareWithInnerAndEdgePoints) {
  // Corners, the centre and a point on the bottom edge: only the corners remain.
  const std::vector<P> points = {{1, 1}, {0, 0}, {2, 0}, {0, 2}, {1, 0}, {2, 2}};
  const std::vector<P> hull = convexHull(points);
  const std::vector<P> expected = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  ASSERT_EQ(hull.size(), expected.size());
  for (std::size_t i = 0; i < hull.size(); ++i) EXPECT_EQ(hull[i], expected[i]) << i;
  EXPECT_GT(signedArea(Ring{hull, true}), 0.0);
}

TEST(Polygon2d, DegenerateInputsGiveNoHull) {
  EXPECT_TRUE(convexHull({}).empty());
  EXPECT_TRUE(convexHull({{0, 0}, {1, 1}}).empty());
  EXPECT_TRUE(convexHull({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).empty());
  EXPECT_TRUE(convexHull({{1, 1}, {1, 1}, {1, 1}}).empty());
}

TEST(Polygon2d, InsideConvexCountsTheBoundary) {
  const std::vector<P> square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_TRUE(insideConvex(square, {1, 1}));
  EXPECT_TRUE(insideConvex(square, {2, 1}));
  EXPECT_TRUE(insideConvex(square, {0, 0}));
  EXPECT_FALSE(insideConvex(square, {2.001, 1}));
  EXPECT_FALSE(insideConvex(square, {-1, -1}));
  EXPECT_FALSE(insideConvex({}, {0, 0}));
}

// Brute force: q is inside the hull of `points` iff it is inside some triangle of them.
bool insideSomeTriangle(const std::vector<P>& points, const P& q) {
  for (std::size_t a = 0; a < points.size(); ++a)
    for (std::size_t b = a + 1; b < points.size(); ++b)
      for (std::size_t c = b + 1; c < points.size(); ++c) {
        const double d1 = cross(points[a], points[b], q);
        const double d2 = cross(points[b], points[c], q);
        const double d3 = cross(points[c], points[a], q);
        if ((d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0)) {
          if (cross(points[a], points[b], points[c]) != 0.0) return true;
        }
      }
  return false;
}

TEST(Polygon2d, RandomHullsAgreeWithABruteForceReference) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> coord(-100.0, 100.0);
  std::uniform_int_distribution<int> count(3, 25);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<P> points(static_cast<std::size_t>(count(rng)));
    for (auto& p : points) p = {coord(rng), coord(rng)};
    const std::vector<P> hull = convexHull(points);
    ASSERT_GE(hull.size(), 3U);
    // Every hull vertex is an input point and every turn is strictly left.
    for (std::size_t i = 0; i < hull.size(); ++i) {
      EXPECT_NE(std::find(points.begin(), points.end(), hull[i]), points.end());
      EXPECT_GT(cross(hull[i], hull[(i + 1) % hull.size()], hull[(i + 2) % hull.size()]), 0.0);
    }
    // Every input point is inside the hull.
    for (const P& p : points) EXPECT_TRUE(insideConvex(hull, p)) << p.transpose();
    // Random queries: the hull and the union of triangles agree, away from the edges.
    for (int k = 0; k < 50; ++k) {
      const P q(coord(rng), coord(rng));
      bool near_edge = false;
      for (std::size_t i = 0; i < hull.size(); ++i) {
        const P e = hull[(i + 1) % hull.size()] - hull[i];
        near_edge = near_edge || std::abs(cross(hull[i], hull[(i + 1) % hull.size()], q)) <
                                     1e-9 * e.squaredNorm();
      }
      if (near_edge) continue;
      EXPECT_EQ(insideConvex(hull, q), insideSomeTriangle(points, q)) << q.transpose();
    }
  }
}

}  // namespace
}  // namespace towerscan::engine
