// Hand-built faces: the point floor of a cell, rim slivers of steel kept out of the seat, and
// the rest: plane on plane on flat noisy faces, on the facet where the gap has a real shape.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/assembly/JointGeometry.h"
#include "engine/core/HeightGrid.h"

#include "tests/engine/assembly/FaceFixture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace towerscan::engine {
namespace {

using fixture::DesignFace;
using fixture::makeFace;
using fixture::placement;

// Deterministic noise in [-1, 1) from a key (splitmix64).
double hashNoise(std::uint64_t key) {
  key += 0x9e3779b97f4a7c15ULL;
  key = (key ^ (key >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  key = (key ^ (key >> 27U)) * 0x94d049bb133111ebULL;
  key ^= key >> 31U;
  return static_cast<double>(key >> 11U) * 0x1.0p-52 - 1.0;
}

// A flat face as a scan sees it: 0.5 mm of noise a point (uniform, σ 0.29) and a bias a
// 100 mm cell of up to 0.25 mm (σ 0.14) that the cell's std/√n does not show.
DesignFace noisyFlatFace(std::uint64_t seed) {
  DesignFace d;
  d.height = [seed](const Eigen::Vector2d& p) {
    const auto ix = static_cast<std::uint64_t>(std::floor(p.x() / 100.0) + 1000.0);
    const auto iy = static_cast<std::uint64_t>(std::floor(p.y() / 100.0) + 1000.0);
    const auto px = static_cast<std::uint64_t>(std::lround(p.x() + 1e5));
    const auto py = static_cast<std::uint64_t>(std::lround(p.y() + 1e5));
    return 0.25 * hashNoise(seed ^ (ix * 4099U + iy)) +
           0.5 * hashNoise((seed + 1U) ^ (px * 1000003U + py));
  };
  return d;
}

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

TEST(JointGeometry, FlatNoisyFacesRestPlaneOnPlane) {
  // Both faces flat on their planes, with noise and per-cell bias: the faces mate, N+1's axis
  // stays on N's (the face planes are exact here). Three noisy cells would tilt it.
  const FaceAnalysis upper =
      makeFace(noisyFlatFace(11), FaceSide::Upper, placement(0, 0, {1e6, 0, 0}));
  const FaceAnalysis lower =
      makeFace(noisyFlatFace(29), FaceSide::Lower, placement(40, 0.3, {0, 1e6, 0}));
  const AssemblyReport r = checkAssembly(upper, lower, {});
  EXPECT_EQ(r.joint.rest, RestKind::PlaneOnPlane);
  EXPECT_LE(r.joint.rest_depth_sigmas, 3.0);
  EXPECT_NEAR(r.placement.lean_mrad, 0.0, 1e-6);
  EXPECT_NEAR(r.joint.wedge_mrad, 0.0, 1e-6);

  AssemblyParams facet_only;
  facet_only.joint.plane_rest_sigmas = -1.0;
  const AssemblyReport tilted = checkAssembly(upper, lower, facet_only);
  EXPECT_EQ(tilted.joint.rest, RestKind::Facet);
  EXPECT_GT(tilted.placement.lean_mrad, 0.005);
}

TEST(JointGeometry, AWedgeUnderHalfTheFaceTipsNPlusOne) {
  // A tapered shim on N's face, 0 at the centre line to 1.9 mm at the +x end (its plane stays
  // the design plane): N+1 rests on the shim's thick end and the far end of the face, tilted
  // 1.9 mm over 12.6 m = 0.15 mrad, even with the noise of the flat faces above.
  DesignFace n = noisyFlatFace(11);
  const auto noise = n.height;
  n.height = [noise](const Eigen::Vector2d& p) {
    return noise(p) + (p.x() > 0.0 ? 3e-4 * p.x() : 0.0);
  };
  const FaceAnalysis upper = makeFace(n, FaceSide::Upper, placement(0, 0, {1e6, 0, 0}));
  const FaceAnalysis lower =
      makeFace(noisyFlatFace(29), FaceSide::Lower, placement(40, 0.3, {0, 1e6, 0}));
  const AssemblyReport r = checkAssembly(upper, lower, {});
  EXPECT_EQ(r.joint.rest, RestKind::Facet);
  EXPECT_GT(r.joint.rest_depth_sigmas, 3.0);
  EXPECT_NEAR(r.placement.lean_mrad, 0.15, 0.04);

  // Noiseless, the facet is exact.
  DesignFace exact;
  exact.height = [](const Eigen::Vector2d& p) { return p.x() > 0.0 ? 3e-4 * p.x() : 0.0; };
  const AssemblyReport e =
      checkAssembly(makeFace(exact, FaceSide::Upper, placement(0, 0, {1e6, 0, 0})),
                    makeFace(DesignFace{}, FaceSide::Lower, placement(40, 0.3, {0, 1e6, 0})), {});
  EXPECT_EQ(e.joint.rest, RestKind::Facet);
  EXPECT_NEAR(e.placement.lean_mrad, 0.15, 0.003);
}

}  // namespace
}  // namespace towerscan::engine
