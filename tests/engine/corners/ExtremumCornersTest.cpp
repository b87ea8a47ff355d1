#include "engine/corners/ExtremumCorners.h"

#include "engine/core/Error.h"
#include "tests/engine/corners/CornerFixtures.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using towerscan::testing::farFrame;
using towerscan::testing::planeOf;
using towerscan::testing::rectangleBoundary;
using towerscan::testing::rectangleCorners;

CornerInput faceInput(double chamfer_mm, double noise_mm) {
  CornerInput input;
  input.frame = farFrame(12.0);
  input.plane = planeOf(input.frame);
  input.outer_boundary_mm = rectangleBoundary(12600.0, 8400.0, chamfer_mm, 2.0, noise_mm, 7);
  return input;
}

TEST(ExtremumCorners, RectangleGivesItsExactCorners) {
  const CornerInput input = faceInput(0.0, 0.0);
  const CornerResult result = extremumCorners(input, {});
  const auto truth = rectangleCorners(12600.0, 8400.0);
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_LT((result.corners[i].plan_mm - truth[i]).norm(), 1e-6) << cornerLabel(c);
    const Eigen::Vector3d world = input.frame.toScan(truth[i]);
    EXPECT_LT((result.corners[i].position_mm - world).norm(), 1e-6) << cornerLabel(c);
  }
  EXPECT_EQ(result.method, "extremum(diagonal)");
}

TEST(ExtremumCorners, EachCornerHasItsOwnFormulaEvenWithThePapersGamma) {
  // A slightly turned rectangle in plan: the paper's formulas would put both left
  // corners on the leftmost point; the corrected ones keep four distinct corners.
  CornerInput input = faceInput(0.0, 0.0);
  const Eigen::Rotation2Dd turn(0.3 * M_PI / 180.0);
  for (auto& p : input.outer_boundary_mm) p = turn * p;
  ExtremumParams params;
  params.gamma = 0.01;
  const CornerResult result = extremumCorners(input, params);
  const auto truth = rectangleCorners(12600.0, 8400.0);
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_LT((result.corners[i].plan_mm - turn * truth[i]).norm(), 1e-6) << cornerLabel(c);
  }
}

TEST(ExtremumCorners, ChamferMovesTheExtremumOffTheSharpCorner) {
  const CornerInput input = faceInput(250.0, 0.0);
  const CornerResult result = extremumCorners(input, {});
  const auto truth = rectangleCorners(12600.0, 8400.0);
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_GT((result.corners[i].plan_mm - truth[i]).norm(), 100.0) << cornerLabel(c);
    EXPECT_GT(result.corners[i].uncertainty_mm, 10.0) << cornerLabel(c);
  }
}

TEST(ExtremumCorners, TooFewPointsThrowNamingTheStage) {
  CornerInput input = faceInput(0.0, 0.0);
  input.outer_boundary_mm.resize(3);
  try {
    (void)extremumCorners(input, {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "corners");
  }
}

}  // namespace
}  // namespace towerscan::engine
