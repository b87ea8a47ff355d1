#include "engine/core/HeightGrid.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace towerscan::engine {
namespace {

TEST(HeightGrid, CellsHoldMeanCountAndSpread) {
  // Cell (0, 0) gets 1, 2, 3 mm; cell (-1, 2) gets 5 mm once.
  const std::vector<Eigen::Vector2d> plan = {{10, 10}, {50, 90}, {99.9, 0.1}, {-1, 250}};
  const std::vector<double> h = {1, 2, 3, 5};
  const HeightGrid grid = buildHeightGrid(plan, h, 100.0);
  ASSERT_EQ(grid.cells.size(), 2U);
  // Sorted by (iy, ix).
  EXPECT_EQ(grid.cells[0].ix, 0);
  EXPECT_EQ(grid.cells[0].iy, 0);
  EXPECT_EQ(grid.cells[0].count, 3U);
  EXPECT_NEAR(grid.cells[0].mean_mm, 2.0, 1e-12);
  EXPECT_NEAR(grid.cells[0].std_mm, 1.0, 1e-12);
  EXPECT_NEAR(grid.cells[0].uncertaintyMm(), 1.0 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(grid.cells[1].ix, -1);
  EXPECT_EQ(grid.cells[1].iy, 2);
  EXPECT_TRUE(std::isinf(grid.cells[1].uncertaintyMm()));
  ASSERT_NE(grid.find({-50, 260}), nullptr);
  EXPECT_EQ(grid.find({-50, 260})->count, 1U);
  EXPECT_EQ(grid.find({150, 10}), nullptr);
  EXPECT_NEAR(grid.centre(grid.cells[1]).x(), -50.0, 1e-12);
}

TEST(HeightGrid, MatchesBruteForceOnRandomPoints) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> xy(-3000.0, 3000.0);
  std::normal_distribution<double> z(0.3, 1.0);
  std::vector<Eigen::Vector2d> plan(20000);
  std::vector<double> h(plan.size());
  for (std::size_t i = 0; i < plan.size(); ++i) {
    plan[i] = {xy(rng), xy(rng)};
    h[i] = z(rng);
  }
  const HeightGrid grid = buildHeightGrid(plan, h, 250.0);
  std::size_t total = 0;
  for (const HeightCell& cell : grid.cells) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      if (std::floor(plan[i].x() / 250.0) == cell.ix &&
          std::floor(plan[i].y() / 250.0) == cell.iy) {
        sum += h[i];
        ++n;
      }
    }
    ASSERT_EQ(n, cell.count);
    EXPECT_NEAR(cell.mean_mm, sum / static_cast<double>(n), 1e-9);
    total += n;
  }
  EXPECT_EQ(total, plan.size());
}

TEST(HeightGrid, RefusesBadInput) {
  EXPECT_THROW((void)buildHeightGrid({{0, 0}}, {}, 100.0), Error);
  EXPECT_THROW((void)buildHeightGrid({{0, 0}}, {1.0}, 0.0), Error);
}

}  // namespace
}  // namespace towerscan::engine
