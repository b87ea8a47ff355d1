// The line fit's outer-ring boundary (CornerInput::face_points_mm): a face seen through the
// segment's open end, whose boundary points fill the whole plate ring.
#include "engine/corners/LineFitCorners.h"
#include "tests/engine/corners/CornerFixtures.h"

#include <gtest/gtest.h>

#include <random>

namespace towerscan::engine {
namespace {

using towerscan::testing::farFrame;
using towerscan::testing::planeOf;
using towerscan::testing::rectangleCorners;

constexpr double kLength = 12600.0;
constexpr double kWidth = 8400.0;

// Points spread evenly over the ring between the outer rectangle and one `plate_mm` inside,
// one per `spacing_mm`² on average, with `noise_mm` in the plan.
std::vector<Eigen::Vector2d> ringPoints(double plate_mm, double spacing_mm, double noise_mm) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(-0.5 * kLength, 0.5 * kLength);
  std::uniform_real_distribution<double> uy(-0.5 * kWidth, 0.5 * kWidth);
  std::normal_distribution<double> noise(0.0, noise_mm);
  const double ring_area = kLength * kWidth - (kLength - 2 * plate_mm) * (kWidth - 2 * plate_mm);
  const auto n = static_cast<std::size_t>(ring_area / (spacing_mm * spacing_mm));
  std::vector<Eigen::Vector2d> out;
  while (out.size() < n) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    if (std::abs(p.x()) < 0.5 * kLength - plate_mm && std::abs(p.y()) < 0.5 * kWidth - plate_mm)
      continue;
    out.emplace_back(p.x() + noise(rng), p.y() + noise(rng));
  }
  return out;
}

CornerInput ringInput(const std::vector<Eigen::Vector2d>& ring) {
  CornerInput input;
  input.frame = farFrame(12.0);
  input.plane = planeOf(input.frame);
  input.outer_boundary_mm = ring;
  return input;
}

double worstError(const CornerResult& result) {
  const auto truth = rectangleCorners(kLength, kWidth);
  double worst = 0.0;
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    worst = std::max(worst, (result.corners[i].plan_mm - truth[i]).norm());
  }
  return worst;
}

TEST(LineFitRing, TheOuterEdgeOfAFilledPlateRingGivesTheCorners) {
  const std::vector<Eigen::Vector2d> ring = ringPoints(60.0, 10.0, 0.3);
  CornerInput input = ringInput(ring);
  // The boundary alone fills the ring: its sides land inside the outer edge.
  EXPECT_GT(worstError(lineFitCorners(input, {})), 10.0);
  input.face_points_mm = &ring;
  const CornerResult result = lineFitCorners(input, {});
  EXPECT_LT(worstError(result), 0.5);
  EXPECT_EQ(result.method, "linefit(boundary)");
}

TEST(LineFitRing, ASparseRingStaysWithinAFewMillimetres) {
  const std::vector<Eigen::Vector2d> ring = ringPoints(60.0, 30.0, 0.3);
  CornerInput input = ringInput(ring);
  input.face_points_mm = &ring;
  EXPECT_LT(worstError(lineFitCorners(input, {})), 3.0);
}

}  // namespace
}  // namespace towerscan::engine
