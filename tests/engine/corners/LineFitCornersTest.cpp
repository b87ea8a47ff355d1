#include "engine/corners/LineFitCorners.h"

#include "engine/core/Error.h"
#include "tests/engine/corners/CornerFixtures.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace towerscan::engine
