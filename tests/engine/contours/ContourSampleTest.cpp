#include "engine/contours/ContourSample.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace towerscan::engine {
namespace {

// Uniform points on a 1000 × 60 mm strip.
std::vector<Eigen::Vector2d> strip(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(0.0, 1000.0), y(0.0, 60.0);
  std::vector<Eigen::Vector2d> out(n);
  for (auto& p : out) p = {x(rng), y(rng)};
  return out;
}

TEST(ContourSample, DenseFaceKeepsAboutACellsWorthWhateverTheDensity) {
  const auto a = contourSample(strip(200'000, 1), {.cell_mm = 3.0});
  const auto b = contourSample(strip(400'000, 2), {.cell_mm = 3.0});
  EXPECT_FALSE(a.all_points);
  const double cells = (1000.0 / 3.0) * (60.0 / 3.0);
  EXPECT_NEAR(static_cast<double>(a.occupied_cells), cells, 0.05 * cells);
  // One point per cell plus the rim's extremes: bounded, and the same at twice the density.
  EXPECT_LT(a.points_mm.size(), static_cast<std::size_t>(1.2 * cells));
  EXPECT_LT(static_cast<double>(b.points_mm.size()),
            1.05 * static_cast<double>(a.points_mm.size()));
}

TEST(ContourSample, RimKeepsItsOwnExtremePoints) {
  const auto pts = strip(200'000, 3);
  const auto s = contourSample(pts, {.cell_mm = 3.0});
  const auto edge = [](const std::vector<Eigen::Vector2d>& v, auto key) {
    return key(*std::min_element(v.begin(), v.end(),
                                 [&](const auto& p, const auto& q) { return key(p) < key(q); }));
  };
  const auto x = [](const Eigen::Vector2d& p) { return p.x(); };
  const auto minus_y = [](const Eigen::Vector2d& p) { return -p.y(); };
  EXPECT_EQ(edge(s.points_mm, x), edge(pts, x));
  EXPECT_EQ(edge(s.points_mm, minus_y), edge(pts, minus_y));
  // Every sample point is an input point.
  EXPECT_TRUE(std::all_of(s.points_mm.begin(), s.points_mm.begin() + 100, [&](const auto& p) {
    return std::find(pts.begin(), pts.end(), p) != pts.end();
  }));
}

TEST(ContourSample, SparseFaceKeepsEveryPoint) {
  const auto pts = strip(2'000, 4);  // about 5.5 mm apart
  const auto s = contourSample(pts, {.cell_mm = 3.0});
  EXPECT_TRUE(s.all_points);
  EXPECT_EQ(s.points_mm, pts);
}

TEST(ContourSample, BadCellThrows) {
  EXPECT_THROW((void)contourSample(strip(10, 5), {.cell_mm = 0.0}), Error);
}

}  // namespace
}  // namespace towerscan::engine
