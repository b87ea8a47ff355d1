#include "engine/registration/Icp.h"

#include "engine/core/Error.h"
#include "engine/pipeline/Analyze.h"
#include "engine/registration/Stations.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace towerscan::engine {
namespace {

// A rigid motion about `centre` that moves points within 10 m of it by up to
// shift_mm + 10 m · turn.
Eigen::Isometry3d perturbation(std::mt19937_64& rng, double shift_mm, double turn_deg,
                               const Eigen::Vector3d& centre) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::Vector3d axis(unit(rng), unit(rng), unit(rng));
  axis.normalize();
  Eigen::Vector3d shift(unit(rng), unit(rng), unit(rng));
  shift = shift.normalized() * shift_mm;
  const double angle = turn_deg * std::numbers::pi / 180.0;
  return Eigen::Translation3d(centre + shift) * Eigen::AngleAxisd(angle, axis) *
         Eigen::Translation3d(-centre);
}

SynthPair scene(int clutter_objects) {
  SynthParams params;
  params.points = 300'000;
  params.seed = 3;
  params.yaw_deg = 20.0;
  params.offset_mm = {2.5e6, 1.1e6, 3.0e4};
  params.clutter_objects = clutter_objects;
  params.threads = 2;
  return synthesizePair(params);
}

const SynthPair& pair() {
  static const SynthPair p = scene(SynthParams{}.clutter_objects);
  return p;
}

// The same scene with 16 clutter objects instead of 6: at 300k points the relative slide of
// the two station pairs along the long walls is fixed only by the poles and boxes they both
// see (docs/ACCURACY.md, "Multi-station"); with 6 the corners land 0.25-0.44 mm off, too
// close to the 0.5 mm target for a test, while the 2M-point bench lands within 0.05 mm.
const SynthPair& clutteredPair() {
  static const SynthPair p = scene(16);
  return p;
}

// Each station's position as its (possibly wrong) transform puts it.
std::vector<Eigen::Vector3d> viewpoints(const SynthScan& scan,
                                        const std::vector<Eigen::Isometry3d>& moves) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t s = 0; s < scan.stations.size(); ++s) {
    out.push_back(moves[s] * scan.stations[s].position_mm);
  }
  return out;
}

// Largest distance any point of station s moved between `a` and `b` (same order).
double largestDisplacement(const Cloud& a, const Cloud& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, (a.world(i) - b.world(i)).norm());
  return worst;
}

IcpParams testParams() {
  IcpParams params;
  // 200k points over ~700 m² are ~50 mm apart: correspondences must reach that far.
  params.leaf_mm = 40.0;
  params.min_distance_mm = 80.0;
  params.threads = 2;
  return params;
}

TEST(Icp, ExactStationsStayPut) {
  Cloud cloud = pair().upper.cloud;
  const IcpResult result = registerStations(cloud, testParams());
  applyStationCorrections(cloud, result.corrections);
  EXPECT_LT(largestDisplacement(cloud, pair().upper.cloud), 0.3);
  for (const auto& st : result.stations) {
    if (st.anchor) continue;
    EXPECT_TRUE(st.applied);
    EXPECT_TRUE(st.converged);
    EXPECT_GT(st.fitness, 0.3);
    EXPECT_LT(st.rmse_mm, 1.5);  // the synthetic range noise is 1 mm
    EXPECT_LT(st.correction_mm, 0.3);
    EXPECT_LT(st.correction_deg, 0.01);
  }
}

TEST(Icp, ExactStationsWithViewpointsStayPut) {
  const SynthScan& scan = clutteredPair().upper;
  Cloud cloud = scan.cloud;
  IcpParams params = testParams();
  params.viewpoints_mm = viewpoints(
      scan, std::vector<Eigen::Isometry3d>(scan.stations.size(), Eigen::Isometry3d::Identity()));
  const IcpResult result = registerStations(cloud, params);
  applyStationCorrections(cloud, result.corrections);
  EXPECT_LT(largestDisplacement(cloud, scan.cloud), 0.3);
  for (const auto& st : result.stations) {
    if (st.anchor) continue;
    EXPECT_TRUE(st.applied);
    EXPECT_TRUE(st.converged);
    EXPECT_LT(st.correction_mm, 0.3);
    EXPECT_LT(st.correction_deg, 0.005);
  }
}

// Issue 8's target: stations 1-3 all moved by 20 mm and 0.2° about the scan centre (points
// up to ~75 mm off); joint ICP with viewpoints brings the upper corners within 0.5 mm of the
// unperturbed scan's.
class PerturbedStations : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(PerturbedStations, RecoverTheCornersWithinHalfAMillimetre) {
  const SynthScan& scan = clutteredPair().upper;
  Cloud cloud = scan.cloud;
  const Bounds bounds = boundsOf(cloud);
  const Eigen::Vector3d centre = bounds.min_mm + 0.5 * bounds.extent_mm();
  std::mt19937_64 rng(GetParam());
  std::vector<Eigen::Isometry3d> moves(scan.stations.size(), Eigen::Isometry3d::Identity());
  for (std::size_t s = 1; s < moves.size(); ++s) moves[s] = perturbation(rng, 20.0, 0.2, centre);
  applyStationCorrections(cloud, moves);
  ASSERT_GT(largestDisplacement(cloud, scan.cloud), 40.0);
  IcpParams params = testParams();
  params.viewpoints_mm = viewpoints(scan, moves);
  const IcpResult result = registerStations(cloud, params);
  applyStationCorrections(cloud, result.corrections);
  EXPECT_TRUE(result.warnings.empty()) << result.warnings.front();
  for (const auto& st : result.stations) {
    if (st.anchor) continue;
    EXPECT_TRUE(st.applied);
    EXPECT_TRUE(st.converged);
    EXPECT_GT(st.fitness, 0.2);
    EXPECT_LT(st.rmse_mm, 1.5);
    EXPECT_GT(st.correction_mm, 5.0);
  }
  EXPECT_LT(largestDisplacement(cloud, scan.cloud), 0.5);
  AnalysisParams analysis;
  const Execution run{.threads = 2};
  const ScanAnalysis truth = analyzeScan(scan.cloud, analysis, run);
  const ScanAnalysis refined = analyzeScan(cloud, analysis, run);
  ASSERT_TRUE(truth.upper.has_value());
  ASSERT_TRUE(refined.upper.has_value());
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_LT((truth.upper->corners[c].position_mm - refined.upper->corners[c].position_mm).norm(),
              0.5)
        << "corner " << c;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, PerturbedStations, ::testing::Values(11U, 12U));

// 300 mm and 1° is far beyond what target-based transforms get wrong: the station is not
// pulled somewhere plausible-looking but kept as given, with a warning.
TEST(Icp, ADivergentStationKeepsItsTransformAndWarns) {
  const SynthScan& scan = clutteredPair().upper;
  Cloud cloud = scan.cloud;
  const Bounds bounds = boundsOf(cloud);
  const Eigen::Vector3d centre = bounds.min_mm + 0.5 * bounds.extent_mm();
  std::mt19937_64 rng(7);
  std::vector<Eigen::Isometry3d> moves(scan.stations.size(), Eigen::Isometry3d::Identity());
  moves[2] = perturbation(rng, 300.0, 1.0, centre);
  applyStationCorrections(cloud, moves);
  IcpParams params = testParams();
  params.viewpoints_mm = viewpoints(scan, moves);
  params.max_iterations = 20;  // enough to see it leave the bounds
  const IcpResult result = registerStations(cloud, params);
  EXPECT_FALSE(result.stations[2].applied);
  EXPECT_TRUE(result.corrections[2].isApprox(Eigen::Isometry3d::Identity()));
  ASSERT_FALSE(result.stations[2].warnings.empty());
  EXPECT_NE(result.stations[2].warnings[0].find("its transform is kept"), std::string::npos);
  // The others still register against the stations that are right.
  for (std::size_t s : {1U, 3U}) {
    EXPECT_TRUE(result.stations[s].applied) << s;
    EXPECT_LT(result.stations[s].correction_mm, 0.5) << s;
  }
}

TEST(Icp, ACorrectionBeyondTheBoundKeepsTheGivenTransform) {
  const Cloud& truth = pair().upper.cloud;
  Cloud cloud = truth;
  std::vector<Eigen::Isometry3d> moves(pair().upper.stations.size(), Eigen::Isometry3d::Identity());
  moves[2] = Eigen::Translation3d(30.0, 0.0, 0.0) * Eigen::Isometry3d::Identity();
  applyStationCorrections(cloud, moves);
  IcpParams params = testParams();
  params.max_correction_mm = 10.0;
  const IcpResult result = registerStations(cloud, params);
  EXPECT_FALSE(result.stations[2].applied);
  EXPECT_TRUE(result.corrections[2].isApprox(Eigen::Isometry3d::Identity()));
  bool warned = false;
  for (const auto& w : result.warnings) warned = warned || w.find("station 2") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Icp, AStationWithoutOverlapDivergesAndKeepsItsTransform) {
  const Cloud& truth = pair().upper.cloud;
  Cloud cloud = truth;
  std::vector<Eigen::Isometry3d> moves(pair().upper.stations.size(), Eigen::Isometry3d::Identity());
  moves[1] = Eigen::Translation3d(0.0, 0.0, 50'000.0) * Eigen::Isometry3d::Identity();
  applyStationCorrections(cloud, moves);
  const IcpResult result = registerStations(cloud, testParams());
  EXPECT_FALSE(result.stations[1].applied);
  ASSERT_FALSE(result.stations[1].warnings.empty());
  EXPECT_NE(result.stations[1].warnings[0].find("diverged"), std::string::npos);
}

TEST(Icp, OneStationIsAWarningAndBadParamsThrow) {
  Cloud single;
  single.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const IcpResult one = registerStations(single, IcpParams{});
  ASSERT_EQ(one.corrections.size(), 1U);
  EXPECT_FALSE(one.warnings.empty());
  EXPECT_THROW((void)registerStations(Cloud{}, IcpParams{}), Error);
  IcpParams bad;
  bad.min_distance_mm = 200.0;
  EXPECT_THROW((void)registerStations(single, bad), Error);
}

TEST(Icp, SameResultForAnyThreadCount) {
  Cloud cloud = pair().upper.cloud;
  std::mt19937_64 rng(5);
  std::vector<Eigen::Isometry3d> moves(pair().upper.stations.size(), Eigen::Isometry3d::Identity());
  moves[3] = perturbation(rng, 10.0, 0.1, cloud.world(0));
  applyStationCorrections(cloud, moves);
  IcpParams one = testParams();
  one.threads = 1;
  IcpParams two = one;
  two.threads = 2;
  const IcpResult a = registerStations(cloud, one);
  const IcpResult b = registerStations(cloud, two);
  for (std::size_t s = 0; s < a.corrections.size(); ++s) {
    EXPECT_TRUE(a.corrections[s].isApprox(b.corrections[s], 0.0)) << s;
  }
}

}  // namespace
}  // namespace towerscan::engine
