// Hand-built faces: the point floor of a cell, and rim slivers of steel kept out of the seat.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/assembly/JointGeometry.h"
#include "engine/core/HeightGrid.h"

#include "tests/engine/assembly/FaceFixture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace towerscan::engine {
namespace {

using fixture::DesignFace;
using fixture::makeFace;
using fixture::placement;

TEST(JointGeometry, CellPointFloorIsAShareOfTheMedianCount) {
  // Cells of 2, 8, 40, 40 and 40 points.
  std::vector<Eigen::Vector2d> plan;
  std::size_t cell = 0;
  for (const std::size_t n : {2U, 8U, 40U, 40U, 40U}) {
    for (std::size_t i = 0; i < n; ++i)
      plan.emplace_back(100.0 * static_cast<double>(cell) + 50.0, 50.0);
    ++cell;
  }
  const HeightGrid grid = buildHeightGrid(plan, std::vector<double>(plan.size(), 0.0), 100.0);
  JointParams params;
  // The median of the cells holding min_cell_points (3): 40, a quarter of it 10.
  EXPECT_EQ(cellPointFloor(grid, params), 10U);
  params.min_cell_share = 0.0;
  EXPECT_EQ(cellPointFloor(grid, params), 3U);
  params.min_cell_points = 9;
  EXPECT_EQ(cellPointFloor(grid, params), 9U);
  EXPECT_EQ(cellPointFloor(HeightGrid{}, params), 9U);
}

TEST(JointGeometry, ASliverOfSteelCarriesNoPartOfNPlusOne) {
  // A 1 mm high wall of one point column (10 points a cell against 60 on the plate ring):
  // a sliver, whose mean a scan would bias. N+1 rests level on the ring instead of on it.
  DesignFace n;
  n.spacing_mm = 10.0;
  n.walls = {
      Eigen::AlignedBox2d(Eigen::Vector2d(1994.0, -4100.0), Eigen::Vector2d(1996.0, 4100.0))};
  const auto on_wall = [](const Eigen::Vector2d& p) { return std::abs(p.x() - 1995.0) < 1.0; };
  n.height = [on_wall](const Eigen::Vector2d& p) { return on_wall(p) ? 1.0 : 0.0; };
  DesignFace n1;  // the same wall, flat: the gap map covers the steel both faces have
  n1.spacing_mm = 10.0;
  n1.walls = n.walls;
  const FaceAnalysis upper = makeFace(n, FaceSide::Upper, placement(0, 0, {1e6, 0, 0}));
  const FaceAnalysis lower = makeFace(n1, FaceSide::Lower, placement(40, 0.3, {0, 1e6, 0}));
  const AssemblyReport r = checkAssembly(upper, lower, {});
  EXPECT_NEAR(r.placement.lean_mrad, 0.0, 1e-6);
  std::size_t wall_cells = 0;
  for (const GapCell& g : r.joint.gap_map) {
    if (std::abs(g.plan_mm.x() - 1995.0) < 5.0) {
      ++wall_cells;
      EXPECT_FALSE(g.has_verdict);
    }
  }
  EXPECT_GT(wall_cells, 50U);
  EXPECT_NEAR(r.joint.contact_ratio, 1.0, 1e-12);

  // Counted as a cell like the others, the wall lifts and tips N+1.
  AssemblyParams every_cell;
  every_cell.joint.min_cell_share = 0.0;
  const AssemblyReport tipped = checkAssembly(upper, lower, every_cell);
  EXPECT_GT(tipped.placement.lean_mrad, 0.05);
  EXPECT_LT(tipped.joint.contact_ratio, 0.9);
}

}  // namespace
}  // namespace towerscan::engine
