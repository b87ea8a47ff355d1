#include "engine/contours/AlphaShape.h"

#include "engine/core/Error.h"
#include "engine/core/Polygon2d.h"
#include "tests/engine/contours/FaceFixtures.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>
#include <utility>

namespace towerscan::engine {
namespace {

using fixtures::distanceToRings;

double nearestVertex(const Ring& ring, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (const auto& v : ring.vertices_mm) best = std::min(best, (v - p).norm());
  return best;
}

TEST(AlphaShapeTest, FilledRectangleGivesOneOuterRingWithItsCornersAndPerimeter) {
  const auto points = fixtures::filledRectangle(1000, 600, 2.0, 0.3, 7);
  const ContourResult result = alphaShapeContour(points, {.alpha_mm = 10.0});
  ASSERT_EQ(result.rings.size(), 1u);
  const Ring& outer = result.rings.front();
  EXPECT_TRUE(outer.is_outer);
  EXPECT_GT(signedArea(outer), 0.0);
  EXPECT_NEAR(signedArea(outer), 1000.0 * 600.0, 0.005 * 1000.0 * 600.0);
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(1000, 0),
                                        Eigen::Vector2d(1000, 600), Eigen::Vector2d(0, 600)}) {
    EXPECT_LT(nearestVertex(outer, corner), 2.0);
  }
  // The jittered edge makes the boundary zig-zag a little longer than the straight side.
  EXPECT_NEAR(result.outer_length_mm, 3200.0, 0.04 * 3200.0);
  EXPECT_GT(result.outer_length_mm, 3200.0 - 2.0);
  EXPECT_DOUBLE_EQ(result.outer_length_mm, perimeter(outer));
  EXPECT_EQ(result.boundary_point_count, result.boundary_points_mm.size());
  EXPECT_EQ(result.boundary_points_mm.size(), outer.vertices_mm.size());
  const std::vector<Ring> truth = {fixtures::rectangle(1000, 600)};
  for (const auto& p : result.boundary_points_mm) EXPECT_LT(distanceToRings(p, truth), 0.31);
  EXPECT_TRUE(result.warnings.empty());
  EXPECT_EQ(result.method, "alpha(alpha=10 mm)");
}

TEST(AlphaShapeTest, ChamferedRectangleFollowsTheChamfers) {
  const double w = 800, h = 500, c = 100;
  const auto points = fixtures::gridPoints(0, 0, w, h, 2.0, 0.3, 11, [=](double x, double y) {
    return x + y >= c && (w - x) + y >= c && (w - x) + (h - y) >= c && x + (h - y) >= c;
  });
  const ContourResult result = alphaShapeContour(points, {.alpha_mm = 10.0});
  ASSERT_EQ(result.rings.size(), 1u);
  const std::vector<Ring> truth = {fixtures::chamferedRectangle(w, h, c)};
  for (const auto& p : result.boundary_points_mm) EXPECT_LT(distanceToRings(p, truth), 2.0);
  // No boundary point near the cut-off sharp corners.
  EXPECT_GT(nearestVertex(result.rings.front(), {0, 0}), 0.7 * c);
  EXPECT_GT(nearestVertex(result.rings.front(), {w, h}), 0.7 * c);
  const double length = 2 * (w + h) - 8 * c + 4 * c * std::sqrt(2.0);
  EXPECT_NEAR(result.outer_length_mm, length, 0.05 * length);
}

TEST(AlphaShapeTest, RectangularRingGivesAnOuterRingAndAClockwiseHole) {
  const double w = 1200, h = 800, wall = 60;
  const auto points = fixtures::rectangularRing(w, h, wall, 2.0, 0.3, 3);
  const ContourResult result = alphaShapeContour(points, {.alpha_mm = 10.0});
  ASSERT_EQ(result.rings.size(), 2u);
  const Ring& outer = result.rings[0];
  const Ring& hole = result.rings[1];
  EXPECT_TRUE(outer.is_outer);
  EXPECT_FALSE(hole.is_outer);
  EXPECT_GT(signedArea(outer), 0.0);
  EXPECT_LT(signedArea(hole), 0.0);
  EXPECT_NEAR(signedArea(outer), w * h, 0.01 * w * h);
  // The inner edge sits between the last wall column and the first missing one.
  const double inner = (w - 2 * wall) * (h - 2 * wall);
  EXPECT_NEAR(-signedArea(hole), inner, 0.02 * inner);
  EXPECT_NEAR(result.outer_length_mm, 2 * (w + h), 0.04 * 2 * (w + h));
}

TEST(AlphaShapeTest, MultiscaleUnitesTheBoundariesOfEveryAlpha) {
  // A narrow slot (12 mm wide) is open at α = 5 mm but bridged at α = 20 mm.
  const auto points = fixtures::gridPoints(0, 0, 600, 400, 2.0, 0.3, 5, [](double x, double y) {
    return !(x > 294 && x < 306 && y > 200);
  });
  const AlphaSpectrum spectrum = buildAlphaSpectrum(points);
  const AlphaBoundary fine = alphaBoundary(spectrum, points, 5.0);
  const AlphaBoundary coarse = alphaBoundary(spectrum, points, 20.0);
  EXPECT_GT(fine.boundary_indices.size(), coarse.boundary_indices.size() + 150);

  const ContourResult multi =
      multiscaleAlphaContour(points, {.alphas_mm = {20, 5, 10}, .delta_mm = 0});
  std::set<std::pair<double, double>> got;
  for (const auto& p : multi.boundary_points_mm) got.insert({p.x(), p.y()});
  for (const auto* b : {&fine, &coarse}) {
    for (const std::uint32_t v : b->boundary_indices) {
      EXPECT_TRUE(got.count({points[v].x(), points[v].y()}) == 1);
    }
  }
  // Rings come from the largest α, which has bridged the slot.
  ASSERT_EQ(multi.rings.size(), coarse.rings.size());
  EXPECT_NEAR(multi.outer_length_mm, perimeter(coarse.rings.front()), 1e-9);
  EXPECT_EQ(multi.method, "multiscale_alpha(alphas=5,10,20 mm, delta=0 mm)");

  // δ widens the fused set by the face points close to it (eq. 14).
  const ContourResult widened =
      multiscaleAlphaContour(points, {.alphas_mm = {5, 10, 20}, .delta_mm = 2.5});
  EXPECT_GT(widened.boundary_points_mm.size(), multi.boundary_points_mm.size());
  for (const auto& p : widened.boundary_points_mm) {
    double nearest = 1e300;
    for (const auto& q : multi.boundary_points_mm) nearest = std::min(nearest, (p - q).norm());
    EXPECT_LE(nearest, 2.5);
  }
}

TEST(AlphaShapeTest, MultiscaleWarnsAboutAlphasBelowTheSpacing) {
  // A grid 7.5 mm apart: its triangles' circumradii are about 5.3 mm, so α = 5 mm keeps
  // only some of them and 0.5 mm none.
  const auto points = fixtures::filledRectangle(300, 300, 7.5, 0.5, 21);
  const ContourResult result =
      multiscaleAlphaContour(points, {.alphas_mm = {0.5, 5, 40}, .delta_mm = 0});
  ASSERT_EQ(result.warnings.size(), 2u);
  EXPECT_NE(result.warnings[0].find("alpha 0.5 mm keeps no triangle"), std::string::npos);
  EXPECT_NE(result.warnings[1].find("small for the point spacing"), std::string::npos);
  EXPECT_NE(result.warnings[1].find("alpha 5 mm"), std::string::npos);
  EXPECT_EQ(result.rings.size(), 1u);
}

TEST(AlphaShapeTest, MultiscaleAlphasCanFollowThePointSpacing) {
  // The paper's radii for 2 mm spacing, on a face sampled 7.5 mm apart: scaled by 3.75.
  const auto points = fixtures::filledRectangle(600, 400, 7.5, 0.5, 22);
  const ContourResult result = multiscaleAlphaContour(
      points, {.alphas_mm = {5, 10, 20}, .delta_mm = 0, .reference_spacing_mm = 2.0});
  EXPECT_TRUE(result.warnings.empty()) << result.warnings.front();
  ASSERT_EQ(result.rings.size(), 1u);
  EXPECT_NEAR(signedArea(result.rings.front()), 600.0 * 400.0, 0.01 * 600.0 * 400.0);
  // The method names the radii it used, about 18.75, 37.5 and 75 mm.
  const auto open = result.method.find("alphas=") + 7;
  EXPECT_NEAR(std::stod(result.method.substr(open)), 18.75, 18.75 * 0.2) << result.method;
  EXPECT_THROW((void)multiscaleAlphaContour(points, {.reference_spacing_mm = -1.0}), Error);
}

TEST(AlphaShapeTest, DegenerateInputIsRejectedNamingTheStage) {
  const auto expectError = [](const std::vector<Eigen::Vector2d>& points) {
    try {
      (void)alphaShapeContour(points, {});
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.stage(), "contours");
      EXPECT_EQ(e.kind(), ErrorKind::InvalidInput);
    }
  };
  expectError({});
  expectError({{0, 0}, {1, 1}});
  expectError({{0, 0}, {1, 1}, {2, 2}, {3, 3}});
  expectError({{5, 5}, {5, 5}, {5, 5}});
  // A valid face but an α below its spacing keeps nothing: an error, not an empty contour.
  const auto sparse = fixtures::filledRectangle(100, 100, 10.0, 0.0, 1);
  EXPECT_THROW((void)alphaShapeContour(sparse, {.alpha_mm = 2.0}), Error);
  EXPECT_THROW((void)multiscaleAlphaContour(sparse, {.alphas_mm = {1.0, 2.0}}), Error);
  EXPECT_THROW((void)alphaShapeContour(sparse, {.alpha_mm = -1.0}), Error);
}

// Brute force on small random inputs: the triangulation is Delaunay, has 2n − 2 − h
// triangles (h from engine/core/Polygon2d.h, tested against its own brute force), and the
// traced rings are exactly the boundary of the kept triangles.
TEST(AlphaShapeTest, RandomInputsMatchBruteForce) {
  for (std::uint64_t seed = 1; seed <= 25; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> size(3, 200);
    std::uniform_real_distribution<double> coord(0.0, 100.0);
    std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(size(rng)));
    for (auto& p : points) p = {coord(rng), coord(rng)};
    SCOPED_TRACE("seed " + std::to_string(seed) + ", n " + std::to_string(points.size()));

    const AlphaSpectrum s = buildAlphaSpectrum(points);
    const std::size_t n = points.size();
    const std::size_t h = convexHull(points).size();
    EXPECT_EQ(s.vertex_count, n);
    EXPECT_EQ(s.hull_vertex_count, h);
    ASSERT_EQ(s.triangles.size(), 2 * n - 2 - h);

    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
      const auto& a = points[s.triangles[t][0]];
      const auto& b = points[s.triangles[t][1]];
      const auto& c = points[s.triangles[t][2]];
      const Eigen::Vector2d ab = b - a, ac = c - a;
      const double d = 2.0 * (ab.x() * ac.y() - ab.y() * ac.x());
      ASSERT_GT(d, 0.0) << "triangle " << t << " is not counter-clockwise";
      const Eigen::Vector2d centre =
          a + Eigen::Vector2d(ac.y() * ab.squaredNorm() - ab.y() * ac.squaredNorm(),
                              ab.x() * ac.squaredNorm() - ac.x() * ab.squaredNorm()) /
                  d;
      const double radius = (centre - a).norm();
      EXPECT_NEAR(s.circumradius_mm[t], radius, 1e-9 * (1.0 + radius));
      for (const auto& p : points) EXPECT_GE((p - centre).norm(), radius * (1.0 - 1e-9));
    }

    for (const double alpha : {3.0, 8.0, 20.0}) {
      const AlphaBoundary boundary = alphaBoundary(s, points, alpha);
      // Undirected edges of the kept triangles seen once are the boundary.
      std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
      double kept_area = 0.0;
      std::size_t kept = 0;
      for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        if (!(s.circumradius_mm[t] < alpha)) continue;
        ++kept;
        const auto& v = s.triangles[t];
        Ring tri{{points[v[0]], points[v[1]], points[v[2]]}, true};
        kept_area += signedArea(tri);
        for (int i = 0; i < 3; ++i) {
          const auto e =
              std::minmax(v[static_cast<std::size_t>(i)], v[static_cast<std::size_t>((i + 1) % 3)]);
          ++uses[{e.first, e.second}];
        }
      }
      EXPECT_EQ(boundary.kept_triangles, kept);
      std::size_t boundary_edges = 0;
      for (const auto& [edge, count] : uses) boundary_edges += count == 1 ? 1 : 0;

      std::size_t ring_edges = 0;
      double ring_area = 0.0;
      for (const Ring& ring : boundary.rings) {
        ring_area += signedArea(ring);
        EXPECT_EQ(ring.is_outer, signedArea(ring) > 0.0);
        ring_edges += ring.vertices_mm.size();
      }
      EXPECT_EQ(ring_edges, boundary_edges) << "alpha " << alpha;
      EXPECT_NEAR(ring_area, kept_area, 1e-6 * (1.0 + kept_area)) << "alpha " << alpha;
    }
  }
}

}  // namespace
}  // namespace towerscan::engine
