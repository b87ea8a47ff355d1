#include "engine/corners/LineFitCorners.h"

#include "engine/core/Error.h"
#include "tests/engine/corners/CornerFixtures.h"

#include <gtest/gtest.h>

#include <random>

namespace towerscan::engine {
namespace {

using towerscan::testing::farFrame;
using towerscan::testing::planeOf;
using towerscan::testing::rectangleBoundary;
using towerscan::testing::rectangleCorners;
using towerscan::testing::wallCloud;

constexpr double kLength = 12600.0;
constexpr double kWidth = 8400.0;

CornerInput faceInput(double chamfer_mm, double step_mm, double noise_mm) {
  CornerInput input;
  input.frame = farFrame(12.0);
  input.plane = planeOf(input.frame);
  input.outer_boundary_mm = rectangleBoundary(kLength, kWidth, chamfer_mm, step_mm, noise_mm, 3);
  return input;
}

void expectCornersNear(const CornerResult& result, const FaceFrame& frame, double tol_mm) {
  const auto truth = rectangleCorners(kLength, kWidth);
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_LT((result.corners[i].plan_mm - truth[i]).norm(), tol_mm) << cornerLabel(c);
    EXPECT_LT((result.corners[i].position_mm - frame.toScan(truth[i])).norm(), tol_mm)
        << cornerLabel(c);
  }
}

TEST(LineFitCorners, RectangleBoundaryGivesItsExactCorners) {
  const CornerInput input = faceInput(0.0, 2.0, 0.0);
  const CornerResult result = lineFitCorners(input, {});
  expectCornersNear(result, input.frame, 1e-3);
  EXPECT_EQ(result.method, "linefit(boundary)");
}

TEST(LineFitCorners, ChamferedRectangleGivesTheSharpIntersection) {
  const CornerInput input = faceInput(250.0, 2.0, 0.0);
  const CornerResult result = lineFitCorners(input, {});
  expectCornersNear(result, input.frame, 1e-3);
}

TEST(LineFitCorners, SparseNoisyChamferedBoundaryStaysWithinAMillimetre) {
  const CornerInput input = faceInput(250.0, 20.0, 1.0);
  const CornerResult result = lineFitCorners(input, {});
  expectCornersNear(result, input.frame, 1.0);
  // A boundary 20 mm apart may sit up to a spacing inside the edge: the uncertainty
  // says so, though this fixture's boundary happens to be exact.
  for (const Corner& c : result.corners) {
    EXPECT_GT(c.uncertainty_mm, 10.0);
    EXPECT_LT(c.uncertainty_mm, 60.0);
  }
}

TEST(LineFitCorners, SideWallsWithOutliersPinTheCorners) {
  CornerInput input = faceInput(250.0, 10.0, 1.0);
  // The boundary sits 3 mm inside the walls: the walls, which are many and unbiased,
  // must dominate the fused line.
  input.outer_boundary_mm = rectangleBoundary(kLength - 6.0, kWidth - 6.0, 250.0, 10.0, 1.0, 5);
  const Cloud walls = wallCloud(input.frame, kLength, kWidth, 20.0, 1.0, 0.06, 11);
  input.cloud = &walls;
  const CornerResult result = lineFitCorners(input, {});
  EXPECT_EQ(result.method, "linefit(walls+boundary)");
  expectCornersNear(result, input.frame, 0.5);
}

TEST(LineFitCorners, CircleHasNoFourSides) {
  CornerInput input = faceInput(0.0, 2.0, 0.0);
  input.outer_boundary_mm.clear();
  for (int i = 0; i < 5000; ++i) {
    const double a = 2.0 * M_PI * i / 5000.0;
    input.outer_boundary_mm.emplace_back(4000.0 * std::cos(a), 4000.0 * std::sin(a));
  }
  try {
    (void)lineFitCorners(input, {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "corners");
    EXPECT_NE(e.message().find("four sides"), std::string::npos) << e.message();
  }
}

/// The lower end face of a chamfered segment seen partly, as in synth seed 7: the
/// boundary stops `hidden_mm` short of the right side, and supports hide the right wall
/// within 1200 mm of the face and on its lower half; the other walls are seen down to
/// 4000 mm. The body lies below the face. `right_stub`: a 1 m stub of the right side's
/// boundary is seen, 5 mm inside (too short to give the side).
struct PartlySeenFace {
  CornerInput input;
  Cloud walls;
};

PartlySeenFace partlySeenFace(bool right_wall_seen, bool right_stub = false) {
  PartlySeenFace face;
  CornerInput& input = face.input;
  input.frame = farFrame(12.0);
  input.plane = planeOf(input.frame);
  input.body_side = -1;
  const double hx = kLength / 2.0;
  const double hy = kWidth / 2.0;
  const double chamfer = 250.0;
  for (const auto& p : rectangleBoundary(kLength, kWidth, chamfer, 10.0, 0.5, 21)) {
    if (p.x() < hx - 950.0) input.outer_boundary_mm.push_back(p);
  }
  for (double y = 2500.0; right_stub && y <= 3500.0; y += 10.0) {
    input.outer_boundary_mm.emplace_back(hx - 5.0, y);
  }
  Cloud& walls = face.walls;
  walls.origin_mm = input.frame.origin_mm;
  std::mt19937_64 rng(22);
  std::normal_distribution<double> noise(0.0, 0.5);
  const auto add = [&](double x, double y, double h) {
    const Eigen::Vector3d p =
        input.frame.toScan(Eigen::Vector2d(x, y), h) + Eigen::Vector3d(noise(rng), 0.0, 0.0);
    walls.points.push_back(walls.local(p));
  };
  for (double h = -20.0; h >= -4000.0; h -= 40.0) {
    for (double x = -hx + chamfer; x <= hx - chamfer; x += 40.0) {
      add(x, -hy, h);
      add(x, hy, h);
    }
    for (double y = -hy + chamfer; y <= hy - chamfer; y += 40.0) {
      add(-hx, y, h);
      if (right_wall_seen && h < -1200.0 && y > -1000.0) add(hx, y, h);
    }
  }
  input.cloud = &walls;
  return face;
}

TEST(LineFitCorners, SideHiddenNearThePartlySeenFaceTakesItsWallFurtherOff) {
  const PartlySeenFace face = partlySeenFace(true);
  const CornerResult result = lineFitCorners(face.input, {});
  expectCornersNear(result, face.input.frame, 0.5);
  ASSERT_EQ(result.warnings.size(), 1U);
  EXPECT_NE(result.warnings[0].find("right side has too little boundary or side wall near"),
            std::string::npos)
      << result.warnings[0];
  // The extrapolated side is the less certain one.
  const auto at = [&](CornerName c) { return result.corners[static_cast<std::size_t>(c)]; };
  EXPECT_GE(at(CornerName::BottomRight).uncertainty_mm, 1.0);
  EXPECT_GE(at(CornerName::TopRight).uncertainty_mm, 1.0);
  EXPECT_LT(at(CornerName::BottomLeft).uncertainty_mm, 0.5);
  EXPECT_LT(at(CornerName::TopLeft).uncertainty_mm, 0.5);
}

TEST(LineFitCorners, SideWithAShortBoundaryStubTakesItsWallFurtherOff) {
  const PartlySeenFace face = partlySeenFace(true, true);
  const CornerResult result = lineFitCorners(face.input, {});
  expectCornersNear(result, face.input.frame, 0.5);
  ASSERT_EQ(result.warnings.size(), 1U);
  EXPECT_NE(result.warnings[0].find("right side has too little"), std::string::npos)
      << result.warnings[0];
}

TEST(LineFitCorners, SideSeenNowhereHasNoCorner) {
  const PartlySeenFace face = partlySeenFace(false);
  try {
    (void)lineFitCorners(face.input, {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "corners");
    EXPECT_NE(e.message().find("no line found along the right side"), std::string::npos)
        << e.message();
  }
}

}  // namespace
}  // namespace towerscan::engine
