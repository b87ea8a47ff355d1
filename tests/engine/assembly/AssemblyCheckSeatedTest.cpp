// Seated checks on hand-built faces with known answers (tests/engine/assembly/FaceFixture.h).
#include "engine/assembly/AssemblyCheck.h"

#include "tests/engine/assembly/FaceFixture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace towerscan::engine {
namespace {

using fixture::DesignFace;
using fixture::makeFace;
using fixture::placement;

/// An inner wall off the middle, so that the section is not symmetric under a half turn.
DesignFace asymmetric() {
  DesignFace d;
  d.walls.emplace_back(Eigen::Vector2d(-2500, -4200), Eigen::Vector2d(-2460, 4200));
  return d;
}

class SeatedTurns : public ::testing::TestWithParam<double> {};

TEST_P(SeatedTurns, InPlaneErrorsMatchTheLeastSquaresReferenceInAnyFrame) {
  DesignFace n = asymmetric();
  DesignFace n1 = asymmetric();
  n.corner_offsets_mm = {Eigen::Vector2d(3, -2), Eigen::Vector2d(-1, 4), Eigen::Vector2d(2, 2),
                         Eigen::Vector2d(0, -3)};
  n1.corner_offsets_mm = {Eigen::Vector2d(-20, 5), Eigen::Vector2d(12, -9), Eigen::Vector2d(30, 14),
                          Eigen::Vector2d(-6, -25)};
  const double turn = GetParam();
  const FaceAnalysis upper =
      makeFace(n, FaceSide::Upper, placement(23.0, 1.0, {2.5e6, 1.1e6, 3e4}));
  // N+1 in a frame of its own: turned by `turn` plus an odd angle, tilted, kilometres away.
  const FaceAnalysis lower = makeFace(
      n1, FaceSide::Lower, placement(turn + 7.3, 1.7, {-4.1e6, 8.2e5, -2e3}), turn >= 180.0);
  const AssemblyReport report = checkAssembly(upper, lower, {});
  EXPECT_FALSE(report.placement.orientation.ambiguous);
  EXPECT_GT(report.placement.orientation.margin, 3.0);
  const auto expected =
      fixture::leastSquaresResiduals(fixture::designCorners(n1), fixture::designCorners(n));
  for (const CornerName c : kCornerNames) {
    const auto j = static_cast<std::size_t>(c);
    // N's plan frame is the design frame here, so the names are the design's.
    EXPECT_NEAR(report.pairs[j].in_plane_mm, expected[j].norm(), 1e-3) << cornerLabel(c);
    EXPECT_LT((report.pairs[j].in_plane_xy_mm - expected[j]).norm(), 1e-3) << cornerLabel(c);
    EXPECT_NEAR(report.pairs[j].gap_mm, 0.0, 1e-6);
  }
  EXPECT_NEAR(report.placement.lean_mrad, 0.0, 1e-6);
  EXPECT_NEAR(report.joint.contact_ratio, 1.0, 1e-12);
  EXPECT_NEAR(report.joint.wedge_mrad, 0.0, 1e-6);
  // The transform carries N+1's corners onto where the pairs say they are.
  for (const CornerName c : kCornerNames) {
    const auto j = static_cast<std::size_t>(c);
    const auto i = static_cast<std::size_t>(report.pairs[j].lower_corner);
    const Eigen::Vector4d p =
        report.placement.transform * lower.corners[i].position_mm.homogeneous();
    EXPECT_LT((p.head<3>() - upper.corners[j].position_mm - report.pairs[j].delta_mm).norm(), 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(Turns, SeatedTurns, ::testing::Values(0.0, 90.0, 180.0, 270.0),
                         [](const ::testing::TestParamInfo<double>& turn) {
                           return "turn" + std::to_string(static_cast<int>(turn.param));
                         });

TEST(AssemblyCheckSeated, SymmetricSectionIsAmbiguousAndTheHintsDecide) {
  DesignFace d;
  d.corner_offsets_mm[2] = Eigen::Vector2d(25, 15);  // N+1's design top_right is off
  const DesignFace base_design;
  const Eigen::Isometry3d m_n = placement(-40.0, 0.3, {1e6, 2e6, 5e3});
  const Eigen::Isometry3d m_n1 = placement(180.0 + 12.0, 0.8, {3e6, -1e6, 0});
  const FaceAnalysis upper = makeFace(base_design, FaceSide::Upper, m_n);
  const FaceAnalysis lower = makeFace(d, FaceSide::Lower, m_n1, false);
  const AssemblyReport blind = checkAssembly(upper, lower, {});
  EXPECT_TRUE(blind.placement.orientation.ambiguous);
  bool warned = false;
  for (const auto& w : blind.warnings) warned = warned || w.find("design x") != std::string::npos;
  EXPECT_TRUE(warned);

  AssemblyContext hints;
  hints.upper_design_x = m_n.linear() * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d lower_x = m_n1.linear() * Eigen::Vector3d::UnitX();
  hints.lower_design_x = lower_x;
  const AssemblyReport hinted = checkAssembly(upper, lower, {}, hints);
  EXPECT_TRUE(hinted.placement.orientation.ambiguous);
  EXPECT_TRUE(hinted.placement.orientation.hint_used);
  // The off corner is N's top_right: only it carries the error (spread by the fit).
  const auto expected = fixture::leastSquaresResiduals(fixture::designCorners(d),
                                                       fixture::designCorners(base_design));
  for (std::size_t j = 0; j < 4; ++j)
    EXPECT_NEAR(hinted.pairs[j].in_plane_mm, expected[j].norm(), 1e-3) << j;
  // The hint given the other way round picks the other turn.
  hints.lower_design_x = Eigen::Vector3d(-lower_x);
  const AssemblyReport flipped = checkAssembly(upper, lower, {}, hints);
  EXPECT_NE(flipped.placement.orientation.chosen_deg, hinted.placement.orientation.chosen_deg);
}

TEST(AssemblyCheckSeated, FaceTiltGivesPerpendicularityAndLean) {
  DesignFace n;
  n.tilt = Eigen::Vector2d(0.5e-3, 0.0);  // N's upper face 0.5 mrad off square to its axis
  const DesignFace n1;
  const FaceAnalysis upper = makeFace(n, FaceSide::Upper, placement(5, 0.0, {1e6, 0, 0}));
  const FaceAnalysis lower = makeFace(n1, FaceSide::Lower, placement(95, 1.2, {0, 1e6, 0}));
  AssemblyContext context;
  context.next_height_mm = 6000.0;
  AssemblyParams params;
  const AssemblyReport r = checkAssembly(upper, lower, params, context);
  EXPECT_NEAR(r.joint.upper.perpendicularity_mrad, 0.5, 1e-6);
  EXPECT_NEAR(r.joint.upper.perpendicularity_mm, std::tan(0.5e-3) * 12600.0, 1e-6);
  EXPECT_NEAR(r.joint.lower.perpendicularity_mrad, 0.0, 1e-6);
  EXPECT_NEAR(r.placement.lean_mrad, 0.5, 1e-6);
  EXPECT_NEAR(r.placement.lean_mm_at_top, 6000.0 * std::sin(0.5e-3), 1e-6);
  EXPECT_TRUE(r.placement.lean_height_measured);
}

TEST(AssemblyCheckSeated, PadsCarryNPlusOneAndTheRestIsGap) {
  // N's face is 1 mm high within 400 mm of three corners; N+1 rests level on the pads.
  DesignFace n;
  const auto pad = [](const Eigen::Vector2d& p) {
    const bool near_bl = p.x() < -5900 && p.y() < -3800;
    const bool near_br = p.x() > 5900 && p.y() < -3800;
    const bool near_tr = p.x() > 5900 && p.y() > 3800;
    return near_bl || near_br || near_tr;
  };
  n.height = [pad](const Eigen::Vector2d& p) { return pad(p) ? 1.0 : 0.0; };
  const DesignFace n1;
  const FaceAnalysis upper = makeFace(n, FaceSide::Upper, placement(0, 0, {2e6, 0, 0}));
  const FaceAnalysis lower = makeFace(n1, FaceSide::Lower, placement(33, 0.5, {0, 2e6, 0}));
  AssemblyParams params;
  params.joint.min_cell_points = 1;
  const AssemblyReport r = checkAssembly(upper, lower, params);
  ASSERT_FALSE(r.joint.gap_map.empty());
  std::size_t pads = 0;
  for (const GapCell& g : r.joint.gap_map) {
    const bool on_pad = pad(g.plan_mm);
    pads += on_pad;
    // Cells straddling a pad's edge hold a mean between 0 and 1 mm.
    const auto* cell = upper.height_grid.find(g.plan_mm);
    ASSERT_NE(cell, nullptr);
    EXPECT_NEAR(g.gap_mm, 1.0 - cell->mean_mm, 1e-6);
  }
  EXPECT_GT(pads, 10U);
  EXPECT_NEAR(r.joint.min_gap_mm, 0.0, 1e-6);
  EXPECT_NEAR(r.joint.max_gap_mm, 1.0, 1e-6);
  EXPECT_NEAR(r.joint.wedge_mrad, 0.0, 1e-6);
  // Exact heights: every cell has a verdict; in contact are those within 0.5 mm of the pads.
  std::size_t close = 0;
  for (const GapCell& g : r.joint.gap_map) close += g.gap_mm <= 0.5;
  EXPECT_EQ(r.joint.cells_in_contact, close);
  EXPECT_NEAR(r.joint.contact_ratio,
              static_cast<double>(close) / static_cast<double>(r.joint.gap_map.size()), 1e-12);
  for (const auto& p : r.pairs) EXPECT_NEAR(p.gap_mm, 1.0, 1e-6);
}

TEST(AssemblyCheckSeated, ALeaningFieldTiltsNPlusOne) {
  // N's steel rises 0.2 mm per metre along x (a wedge): N+1 rests on the whole face, tilted.
  DesignFace n;
  n.height = [](const Eigen::Vector2d& p) { return 0.2e-3 * p.x(); };
  const DesignFace n1;
  const FaceAnalysis upper = makeFace(n, FaceSide::Upper, placement(10, 0, {0, 0, 0}));
  const FaceAnalysis lower = makeFace(n1, FaceSide::Lower, placement(200, 0, {5e5, 0, 0}));
  const AssemblyReport r = checkAssembly(upper, lower, {});
  EXPECT_NEAR(r.joint.wedge_mrad, 0.2, 1e-6);
  EXPECT_NEAR(r.placement.lean_mrad, 0.2, 1e-6);
  EXPECT_NEAR(r.joint.contact_ratio, 1.0, 1e-12);
  // N+1 rests 3u below its support cells' means (JointParams::support_sigmas); here u is the
  // wedge's own spread within a cell, std/√n of N's cells (N+1's are exact); the gaps
  // themselves carry the field model's smaller uncertainty.
  double u = 0.0;
  for (const HeightCell& c : upper.height_grid.cells)
    if (c.count >= 2) u = std::max(u, c.uncertaintyMm());
  EXPECT_GT(u, 0.0);
  EXPECT_NEAR(r.joint.max_gap_mm, 0.0, 3.0 * u + 1e-9);
}

TEST(AssemblyCheckSeated, TwistIsTheTurnBetweenTheLongSides) {
  // N+1's long sides turned by 2 mm over 12.6 m against its short sides (a rhomboid corner).
  DesignFace n1;
  n1.corner_offsets_mm[1] = Eigen::Vector2d(0, 2.0);
  n1.corner_offsets_mm[2] = Eigen::Vector2d(0, 2.0);
  const DesignFace n;
  const FaceAnalysis upper = makeFace(n, FaceSide::Upper, placement(0, 0, {0, 0, 0}));
  const FaceAnalysis lower = makeFace(n1, FaceSide::Lower, placement(61, 0.2, {7e5, 0, 0}));
  AssemblyParams params;
  params.rule = SeatingRule::CentroidLongSides;
  EXPECT_NEAR(checkAssembly(upper, lower, params).placement.twist_deg, 0.0, 1e-9);
  params.rule = SeatingRule::LeastSquaresCorners;
  // Least squares turns N+1 back by the mean turn of its sides; its long sides keep the rest.
  const AssemblyReport r = checkAssembly(upper, lower, params);
  const auto base = fixture::designCorners(n);
  const auto next = fixture::designCorners(n1);
  double s = 0.0;
  double c = 0.0;
  for (std::size_t j = 0; j < 4; ++j) {
    c += next[j].dot(base[j]);
    s += next[j].x() * base[j].y() - next[j].y() * base[j].x();
  }
  const double fit = std::atan2(s, c);
  const Eigen::Vector2d sides = (next[1] - next[0]) + (next[2] - next[3]);
  const double expected = (fit + std::atan2(sides.y(), sides.x())) * 180.0 / M_PI;
  EXPECT_NEAR(r.placement.twist_deg, expected, 1e-7);
  EXPECT_GT(std::abs(expected), 1e-4);
}

TEST(AssemblyCheckSeated, SiteModeKeepsTheFilesFrame) {
  const DesignFace d;
  const Eigen::Isometry3d m = placement(0, 0, {1e6, 1e6, 0});
  const FaceAnalysis upper = makeFace(d, FaceSide::Upper, m);
  Eigen::Isometry3d above = m;
  above.pretranslate(Eigen::Vector3d(5, 0, 2));
  const FaceAnalysis lower = makeFace(d, FaceSide::Lower, above);
  AssemblyParams params;
  params.mode = PlacementMode::Site;
  const AssemblyReport r = checkAssembly(upper, lower, params);
  EXPECT_TRUE(r.placement.transform.isIdentity(1e-12));
  for (const auto& p : r.pairs) {
    EXPECT_NEAR(p.in_plane_mm, 5.0, 1e-6);
    EXPECT_NEAR(p.gap_mm, 2.0, 1e-6);
  }
  EXPECT_NEAR(r.joint.min_gap_mm, 2.0, 1e-6);
  EXPECT_EQ(r.joint.cells_in_contact, 0U);
  // Seated, N+1 comes down onto N.
  const AssemblyReport seated = checkAssembly(upper, lower, {});
  for (const auto& p : seated.pairs) EXPECT_NEAR(p.error_mm, 0.0, 1e-6);
}

}  // namespace
}  // namespace towerscan::engine
