#include "engine/contours/RasterContour.h"

#include "engine/core/Error.h"
#include "tests/engine/contours/FaceFixtures.h"

#include <gtest/gtest.h>

#include <random>
#include <regex>

namespace towerscan::engine {
namespace {

using fixtures::distanceToRings;

std::vector<Eigen::Vector2d> uniformIn(double w, double h, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(0.0, w), y(0.0, h);
  std::vector<Eigen::Vector2d> points(n);
  for (auto& p : points) p = {x(rng), y(rng)};
  return points;
}

double pixelOf(const ContourResult& result) {
  std::smatch m;
  const std::regex re("pixel=([0-9.]+) mm");
  EXPECT_TRUE(std::regex_search(result.method, m, re)) << result.method;
  return std::stod(m[1]);
}

TEST(RasterContourTest, RectangleEdgesLieWithinAPixelOfTheTruth) {
  const double w = 1000, h = 600;
  const auto points = uniformIn(w, h, 150'000, 17);
  const ContourResult result = rasterContour(points, {});
  const double pixel = pixelOf(result);
  EXPECT_GT(pixel, 1.5);
  EXPECT_LT(pixel, 4.5);

  const std::vector<Ring> truth = {fixtures::rectangle(w, h)};
  ASSERT_FALSE(result.boundary_points_mm.empty());
  std::array<std::size_t, 4> per_side{};
  for (const auto& p : result.boundary_points_mm) {
    ASSERT_LT(distanceToRings(p, truth), pixel) << p.transpose();
    const std::array<double, 4> d = {p.y(), w - p.x(), h - p.y(), p.x()};
    ++per_side[static_cast<std::size_t>(std::min_element(d.begin(), d.end()) - d.begin())];
  }
  // Every side is found along its whole length: about one edge point per pixel.
  EXPECT_GT(per_side[0], 0.9 * w / pixel);
  EXPECT_GT(per_side[1], 0.9 * h / pixel);
  EXPECT_GT(per_side[2], 0.9 * w / pixel);
  EXPECT_GT(per_side[3], 0.9 * h / pixel);

  ASSERT_EQ(result.rings.size(), 1u);
  EXPECT_TRUE(result.rings[0].is_outer);
  EXPECT_GT(signedArea(result.rings[0]), 0.0);
  for (const auto& v : result.rings[0].vertices_mm) EXPECT_LT(distanceToRings(v, truth), pixel);
  EXPECT_NEAR(result.outer_length_mm, 2 * (w + h), 4 * pixel);
  EXPECT_EQ(result.boundary_point_count, result.boundary_points_mm.size());
}

TEST(RasterContourTest, SubPixelEdgesAreCloserThanAPixel) {
  // A regular grid with a fixed pixel: the mean distance to the true edge is well below
  // the pixel, which whole-pixel edges could not give.
  const double w = 500, h = 300;
  const auto points = fixtures::filledRectangle(w, h, 1.0, 0.2, 4);
  const ContourResult result = rasterContour(points, {.pixel_mm = 3.3});
  const std::vector<Ring> truth = {fixtures::rectangle(w, h)};
  double sum = 0.0;
  for (const auto& p : result.boundary_points_mm) sum += distanceToRings(p, truth);
  EXPECT_LT(sum / static_cast<double>(result.boundary_points_mm.size()), 0.25 * 3.3);
}

TEST(RasterContourTest, ChamferedRectangleFollowsTheChamfers) {
  const double w = 800, h = 500, c = 100;
  const auto points = fixtures::gridPoints(0, 0, w, h, 2.0, 0.3, 13, [=](double x, double y) {
    return x + y >= c && (w - x) + y >= c && (w - x) + (h - y) >= c && x + (h - y) >= c;
  });
  const ContourResult result = rasterContour(points, {});
  const double pixel = pixelOf(result);
  const std::vector<Ring> truth = {fixtures::chamferedRectangle(w, h, c)};
  for (const auto& p : result.boundary_points_mm) ASSERT_LT(distanceToRings(p, truth), pixel);
  ASSERT_EQ(result.rings.size(), 1u);
  for (const auto& v : result.rings[0].vertices_mm) EXPECT_LT(distanceToRings(v, truth), pixel);
  const double length = 2 * (w + h) - 8 * c + 4 * c * std::sqrt(2.0);
  EXPECT_NEAR(result.outer_length_mm, length, 0.01 * length);
}

TEST(RasterContourTest, RectangularRingGivesAnOuterRingAndAClockwiseHole) {
  const double w = 1200, h = 800, wall = 60;
  const auto points = fixtures::rectangularRing(w, h, wall, 2.0, 0.3, 9);
  const ContourResult result = rasterContour(points, {});
  const double pixel = pixelOf(result);
  ASSERT_EQ(result.rings.size(), 2u);
  EXPECT_TRUE(result.rings[0].is_outer);
  EXPECT_GT(signedArea(result.rings[0]), 0.0);
  EXPECT_FALSE(result.rings[1].is_outer);
  EXPECT_LT(signedArea(result.rings[1]), 0.0);
  const std::vector<Ring> truth = {
      fixtures::rectangle(w, h),
      fixtures::rectangle(w - 2 * wall, h - 2 * wall, false, {wall, wall})};
  for (const auto& ring : result.rings) {
    for (const auto& v : ring.vertices_mm) EXPECT_LT(distanceToRings(v, truth), 1.5 * pixel);
  }
  for (const auto& p : result.boundary_points_mm) EXPECT_LT(distanceToRings(p, truth), 1.5 * pixel);
  EXPECT_NEAR(-signedArea(result.rings[1]), (w - 2 * wall) * (h - 2 * wall),
              2 * pixel * 2 * (w + h));
}

TEST(RasterContourTest, SpacingEstimateFollowsTheSampling) {
  EXPECT_NEAR(estimateSpacing(fixtures::filledRectangle(400, 300, 2.0, 0.0, 1)), 2.0, 0.5);
  // Uniform random points: the mean spacing sqrt(area / n).
  EXPECT_NEAR(estimateSpacing(uniformIn(400, 300, 30'000, 2)), 2.0, 0.5);
  // A thin ring: the bounding box overstates the spacing tenfold; the estimate does not.
  const auto ring = fixtures::rectangularRing(3000, 2000, 60, 5.0, 0.5, 3);
  EXPECT_NEAR(estimateSpacing(ring), 5.0, 1.5);
}

TEST(RasterContourTest, BadInputIsRejected) {
  EXPECT_THROW((void)rasterContour({{0, 0}, {1, 1}}, {}), Error);
  try {
    (void)rasterContour({{0, 0}, {10, 0}, {20, 0}, {30, 0}}, {});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "contours");
  }
  try {
    (void)rasterContour(fixtures::filledRectangle(10000, 10000, 500, 0, 1), {.pixel_mm = 0.5});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Unsupported);
  }
}

}  // namespace
}  // namespace towerscan::engine
