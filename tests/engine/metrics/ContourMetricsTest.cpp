#include "engine/metrics/ContourMetrics.h"

#include "engine/core/Error.h"
#include "tests/engine/contours/FaceFixtures.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

ContourResult contourOf(const std::vector<Ring>& rings, double step_mm) {
  ContourResult result;
  result.rings = rings;
  result.boundary_points_mm = sampleRings(rings, step_mm);
  finishContour(result);
  return result;
}

TEST(ContourMetricsTest, IdenticalContoursScorePerfectly) {
  const std::vector<Ring> truth = {fixtures::rectangle(100, 50),
                                   fixtures::rectangle(60, 20, false, {20, 15})};
  const ContourMetrics m = compareContours(contourOf(truth, 0.5), truth, {});
  EXPECT_NEAR(m.hausdorff_mm, 0.0, 1e-12);
  EXPECT_NEAR(m.hausdorff_p95_mm, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.completeness_pct, 100.0);
  EXPECT_DOUBLE_EQ(m.overlap_ratio, 1.0);
  EXPECT_NEAR(m.similarity, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.contour_length_mm, 300.0);
  EXPECT_DOUBLE_EQ(m.reference_length_mm, 300.0);
  EXPECT_EQ(m.reference_samples, 2u * (300 + 160));
  EXPECT_EQ(m.extracted_points, m.reference_samples);
}

TEST(ContourMetricsTest, ShiftedCopyIsTheShiftAwayInHausdorffDistance) {
  const double w = 100, h = 50, shift = 3;
  const std::vector<Ring> truth = {fixtures::rectangle(w, h)};
  const std::vector<Ring> moved = {fixtures::rectangle(w, h, true, {shift, 0})};
  const ContourMetrics m = compareContours(contourOf(moved, 0.5), truth, {.epsilon_mm = 1.0});
  EXPECT_NEAR(m.hausdorff_extracted_to_reference_mm, shift, 1e-9);
  EXPECT_NEAR(m.hausdorff_reference_to_extracted_mm, shift, 1e-9);
  EXPECT_NEAR(m.hausdorff_mm, shift, 1e-9);
  EXPECT_NEAR(m.hausdorff_p95_mm, shift, 1e-9);
  // Covered within 1 mm: the top and bottom sides from x = 2 on (2 × 98 mm) and 1 mm at
  // each end of the right side next to the moved top and bottom; of 300 mm.
  EXPECT_NEAR(m.completeness_pct, 100.0 * (2 * 98 + 2) / 300, 1.0);
  EXPECT_LT(m.similarity, m.overlap_ratio);
  EXPECT_GT(m.mean_distance_mm, 0.5);
}

TEST(ContourMetricsTest, PointSetsMatchHandComputedFigures) {
  const std::vector<Eigen::Vector2d> a = {{0, 0}, {10, 0}};
  const std::vector<Eigen::Vector2d> b = {{0, 1}, {10, 0}, {20, 0}};
  const ContourMetrics m = comparePointSets(a, b, {.epsilon_mm = 1.0});
  // a→b: 1, 0. b→a: 1, 0, 10.
  EXPECT_DOUBLE_EQ(m.hausdorff_extracted_to_reference_mm, 1.0);
  EXPECT_DOUBLE_EQ(m.hausdorff_reference_to_extracted_mm, 10.0);
  EXPECT_DOUBLE_EQ(m.hausdorff_mm, 10.0);
  EXPECT_DOUBLE_EQ(m.hausdorff_p95_mm, 10.0);
  // 95th percentiles by rank ⌈0.95 n⌉: a→b the larger of {0, 1}, b→a the largest of three.
  EXPECT_DOUBLE_EQ(m.p95_extracted_to_reference_mm, 1.0);
  EXPECT_DOUBLE_EQ(m.p95_reference_to_extracted_mm, 10.0);
  EXPECT_NEAR(m.completeness_pct, 200.0 / 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.overlap_ratio, 4.0 / 5.0);
  const double d = 0.5 * (0.5 + 11.0 / 3.0);
  EXPECT_NEAR(m.mean_distance_mm, d, 1e-12);
  EXPECT_NEAR(m.similarity, 0.8 / (1.0 + d), 1e-12);
}

TEST(ContourMetricsTest, DistancesToTheReferenceAreToItsEdgesNotItsSamples) {
  // A point 0.1 mm off the middle of a long edge, between two coarse samples.
  const std::vector<Ring> truth = {fixtures::rectangle(100, 50)};
  ContourResult one;
  one.boundary_points_mm = {{50.3, 0.1}};
  const ContourMetrics m = compareContours(one, truth, {.reference_step_mm = 10.0});
  EXPECT_NEAR(m.hausdorff_extracted_to_reference_mm, 0.1, 1e-12);
}

TEST(ContourMetricsTest, SamplingKeepsEveryVertexAndTheStep) {
  const auto samples = sampleRings({fixtures::rectangle(10, 10)}, 3.0);
  ASSERT_EQ(samples.size(), 16u);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_LE((samples[(i + 1) % samples.size()] - samples[i]).norm(), 3.0 + 1e-12);
  }
  EXPECT_EQ(samples[4], Eigen::Vector2d(10, 0));
}

TEST(ContourMetricsTest, EmptyInputIsAnError) {
  try {
    (void)compareContours(ContourResult{}, {fixtures::rectangle(1, 1)}, {});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "metrics");
  }
  EXPECT_THROW((void)comparePointSets({}, {{0, 0}}, {}), Error);
  ContourResult some;
  some.boundary_points_mm = {{0, 0}};
  EXPECT_THROW((void)compareContours(some, {}, {}), Error);
}

}  // namespace
}  // namespace towerscan::engine
