// Hand-built faces: the point floor of a cell, rim slivers of steel kept out of the seat, and
// the rest: plane on plane on flat noisy faces, on the facet where the gap has a real shape.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/assembly/JointGeometry.h"
#include "engine/core/HeightGrid.h"

#include "tests/engine/assembly/FaceFixture.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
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

// A propeller warp of the combined field over a 12.6 × 8.4 m section: ±amplitude at the corners.
double saddle(const Eigen::Vector2d& q, double amplitude_mm) {
  return amplitude_mm * (q.x() / 6300.0) * (q.y() / 4200.0);
}

// The cells of a 100 mm grid on the section's 100 mm plate ring, with the true field `truth`
// measured as a scan would: a 1-sigma std/√n u of 0.05–0.15 mm a cell, and a bias of σ 0.1 mm
// a cell that u does not show (both uniform).
std::vector<CombinedCell> noisyRing(const std::function<double(const Eigen::Vector2d&)>& truth,
                                    std::uint64_t seed) {
  std::vector<CombinedCell> out;
  for (double x = -6250.0; x < 6300.0; x += 100.0) {
    for (double y = -4150.0; y < 4200.0; y += 100.0) {
      if (std::abs(x) < 6200.0 && std::abs(y) < 4100.0) continue;
      CombinedCell c;
      c.base_cell = out.size();
      c.seat_mm = {x, y};
      const auto key = seed ^ (c.base_cell * 7919U);
      c.uncertainty_mm = 0.1 + 0.05 * hashNoise(key);
      c.d_mm = truth(c.seat_mm) + std::sqrt(3.0) * (c.uncertainty_mm * hashNoise(key + 1U) +
                                                    0.1 * hashNoise(key + 2U));
      c.enough_points = true;
      out.push_back(c);
    }
  }
  return out;
}

TEST(JointGeometry, TheFieldModelAveragesTheCellsNoiseOnASaddle) {
  const auto truth = [](const Eigen::Vector2d& q) { return saddle(q, 0.4); };
  const std::vector<CombinedCell> raw = noisyRing(truth, 5);
  const SmoothedField smooth = smoothField(raw, {});
  EXPECT_GE(smooth.model.degree, 2);
  EXPECT_EQ(smooth.model.cells_fitted, raw.size());
  EXPECT_EQ(smooth.model.cells_as_measured, 0U);
  EXPECT_GT(smooth.model.scatter_mm, 0.05);
  EXPECT_LT(smooth.model.scatter_mm, 0.15);
  std::vector<double> raw_error;
  std::vector<double> model_error;
  std::size_t within_2_sigma = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const CombinedCell& c = smooth.cells[i];
    ASSERT_TRUE(c.modelled);
    raw_error.push_back(std::abs(raw[i].d_mm - truth(c.seat_mm)));
    model_error.push_back(std::abs(c.d_mm - truth(c.seat_mm)));
    within_2_sigma += model_error.back() <= 2.0 * c.uncertainty_mm;
    EXPECT_LT(c.uncertainty_mm, 0.05);
  }
  std::sort(raw_error.begin(), raw_error.end());
  std::sort(model_error.begin(), model_error.end());
  const auto p95 = [](const std::vector<double>& v) { return v[v.size() * 95 / 100]; };
  // The cells alone: about 1.6 × their σ of 0.14 mm; the model: within 0.05 mm.
  EXPECT_GT(p95(raw_error), 0.15);
  EXPECT_LT(p95(model_error), 0.05);
  EXPECT_GT(static_cast<double>(within_2_sigma), 0.9 * static_cast<double>(raw.size()));

  // A plane with the same noise stays a plane.
  const SmoothedField plane =
      smoothField(noisyRing([](const Eigen::Vector2d& q) { return 2e-5 * q.x(); }, 5), {});
  EXPECT_EQ(plane.model.degree, 1);
}

TEST(JointGeometry, ABumpStaysInTheMapAsMeasured) {
  // Weld spatter 1.5 mm high on one cell of the warped field.
  const Eigen::Vector2d spatter(-6250.0, 50.0);
  const auto truth = [&](const Eigen::Vector2d& q) {
    return saddle(q, 0.4) + ((q - spatter).norm() < 1.0 ? 1.5 : 0.0);
  };
  const std::vector<CombinedCell> raw = noisyRing(truth, 5);
  const SmoothedField smooth = smoothField(raw, {});
  EXPECT_EQ(smooth.model.cells_as_measured, 1U);
  EXPECT_GE(smooth.model.degree, 2);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const CombinedCell& c = smooth.cells[i];
    if ((c.seat_mm - spatter).norm() < 1.0) {
      EXPECT_FALSE(c.modelled);
      EXPECT_EQ(c.d_mm, raw[i].d_mm);
      EXPECT_EQ(c.uncertainty_mm, raw[i].uncertainty_mm);
    } else {
      EXPECT_TRUE(c.modelled);
      // The bump pulls nothing: its neighbours stay on the warp.
      if ((c.seat_mm - spatter).norm() < 300.0) {
        EXPECT_NEAR(c.d_mm, truth(c.seat_mm), 0.06);
      }
    }
  }

  // The model off: every cell as measured.
  JointParams off;
  off.field_model_max_degree = 0;
  const SmoothedField measured = smoothField(raw, off);
  EXPECT_EQ(measured.model.degree, 0);
  for (std::size_t i = 0; i < raw.size(); ++i) EXPECT_EQ(measured.cells[i].d_mm, raw[i].d_mm);
}

TEST(JointGeometry, TheModelFindsASaddleTheCellsHideInTheirNoise) {
  // A propeller warp of ±0.2 mm on N's noisy face: the model of the joint's field finds it
  // (a degree above 1), while on the flat faces it stays a plane. The tilt is still decided on
  // the cells as measured, which see the warp within their noise: plane on plane.
  DesignFace n = noisyFlatFace(11);
  const auto noise = n.height;
  n.height = [noise](const Eigen::Vector2d& p) { return noise(p) + saddle(p, 0.2); };
  const FaceAnalysis lower =
      makeFace(noisyFlatFace(29), FaceSide::Lower, placement(40, 0.3, {0, 1e6, 0}));
  const AssemblyReport r =
      checkAssembly(makeFace(n, FaceSide::Upper, placement(0, 0, {1e6, 0, 0})), lower, {});
  EXPECT_GE(r.joint.field_model.degree, 2);
  EXPECT_EQ(r.joint.field_model.cells_as_measured, 0U);
  EXPECT_EQ(r.joint.rest, RestKind::PlaneOnPlane);
  const AssemblyReport flat = checkAssembly(
      makeFace(noisyFlatFace(11), FaceSide::Upper, placement(0, 0, {1e6, 0, 0})), lower, {});
  EXPECT_EQ(flat.joint.field_model.degree, 1);
  std::size_t modelled = 0;
  for (const GapCell& g : flat.joint.gap_map) modelled += g.modelled;
  EXPECT_EQ(modelled, flat.joint.field_model.cells_fitted);
}

}  // namespace
}  // namespace towerscan::engine
