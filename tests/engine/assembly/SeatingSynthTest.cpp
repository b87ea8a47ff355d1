// Randomised: a synthetic pair whose lower scan is moved into a frame of its own (any yaw,
// up to 2° of tilt, kilometres away), analysed and seated; the seated in-plane corner errors
// against a brute-force reference from the synthetic truth corners.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/CloudMotion.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include "tests/engine/assembly/SynthTruth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace towerscan::engine {
namespace {

/// The test bound (300k points); bench/seating_bench shows the figures at 1M points.
constexpr double kBoundMm = 2.0;

TEST(SeatingSynth, SeatedInPlaneErrorsMatchTruthAtEveryTurn) {
  SynthParams synth;
  synth.points = 300'000;
  synth.seed = 6;
  const SynthPair pair = synthesizePair(synth);
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
  ASSERT_TRUE(upper.upper.has_value());
  const auto expected = fixture::truthResiduals(pair, 50000, 2e-7);
  const Eigen::Vector3d design_x = pair.design_to_scan.linear() * Eigen::Vector3d::UnitX();

  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> yaw(-20.0, 20.0);
  std::uniform_real_distribution<double> tilt(0.0, 2.0);
  std::uniform_real_distribution<double> km(-5e6, 5e6);
  for (const double turn : {0.0, 90.0, 180.0, 270.0}) {
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.rotate(Eigen::AngleAxisd((turn + yaw(rng)) * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    motion.rotate(
        Eigen::AngleAxisd(tilt(rng) * M_PI / 180.0, Eigen::Vector3d(1.0, 0.3, 0.0).normalized()));
    motion.pretranslate(Eigen::Vector3d(km(rng), km(rng), 0.01 * km(rng)));
    const ScanAnalysis lower = analyzeScan(moved(pair.lower.cloud, motion), params, run);
    ASSERT_TRUE(lower.lower.has_value()) << turn;

    AssemblyContext hints;
    hints.upper_design_x = design_x;
    hints.lower_design_x = Eigen::Vector3d(motion.linear() * design_x);
    const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, {}, hints);
    for (const CornerName c : kCornerNames) {
      const auto j = static_cast<std::size_t>(c);
      const auto& p = report.pairs[j];
      // The right corner of N+1 was set on N's corner j.
      const Eigen::Vector3d back =
          motion.inverse() *
          lower.lower->corners[static_cast<std::size_t>(p.lower_corner)].position_mm;
      EXPECT_LT((back - pair.lower.face.corners_mm[j]).norm(), kBoundMm)
          << turn << " " << cornerLabel(c);
      EXPECT_NEAR(p.in_plane_mm, expected[j].norm(), kBoundMm) << turn << " " << cornerLabel(c);
      EXPECT_LT((p.in_plane_xy_mm - expected[j]).norm(), kBoundMm) << turn << " " << cornerLabel(c);
      EXPECT_LT(std::abs(p.gap_mm), kBoundMm) << turn << " " << cornerLabel(c);
    }
    EXPECT_GT(report.joint.gap_map.size(), 100U) << turn;
  }
}

/// N+1's scan turned by `turn_deg` (and kilometres away), analysed, seated without hints.
struct BlindSeat {
  AssemblyReport report;
  bool right = true;  ///< every N+1 corner set on its own truth corner's partner
};

BlindSeat seatBlind(const SynthPair& pair, const ScanAnalysis& upper, double turn_deg) {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate(Eigen::AngleAxisd(turn_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  motion.rotate(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()));
  motion.pretranslate(Eigen::Vector3d(3e6, -2e6, 1e4));
  const ScanAnalysis lower =
      analyzeScan(moved(pair.lower.cloud, motion), AnalysisParams{}, Execution{.threads = 2});
  BlindSeat out;
  if (!lower.lower) {
    ADD_FAILURE() << "no lower face at " << turn_deg;
    return out;
  }
  out.report = checkAssembly(*upper.upper, *lower.lower, {});
  for (const auto& p : out.report.pairs) {
    const Eigen::Vector3d back =
        motion.inverse() *
        lower.lower->corners[static_cast<std::size_t>(p.lower_corner)].position_mm;
    out.right =
        out.right &&
        (back - pair.lower.face.corners_mm[static_cast<std::size_t>(p.corner)]).norm() < kBoundMm;
  }
  return out;
}

TEST(SeatingSynth, AnOffCentreWallDecidesTheTurnWithoutHints) {
  SynthParams synth;
  synth.points = 300'000;
  synth.seed = 6;
  synth.chamber_wall_offset_mm = 300.0;
  const SynthPair pair = synthesizePair(synth);
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, {}, Execution{.threads = 2});
  ASSERT_TRUE(upper.upper.has_value());
  for (const double turn : {17.0, 197.0}) {
    const BlindSeat seat = seatBlind(pair, upper, turn);
    EXPECT_FALSE(seat.report.placement.orientation.ambiguous) << turn;
    EXPECT_GT(seat.report.placement.orientation.margin, 3.0) << turn;
    EXPECT_TRUE(seat.right) << turn;
  }
}

TEST(SeatingSynth, TheSymmetricSectionIsReportedAmbiguousWithoutHints) {
  SynthParams synth;
  synth.points = 300'000;
  synth.seed = 6;
  const SynthPair pair = synthesizePair(synth);
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, {}, Execution{.threads = 2});
  ASSERT_TRUE(upper.upper.has_value());
  const BlindSeat seat = seatBlind(pair, upper, 197.0);
  EXPECT_TRUE(seat.report.placement.orientation.ambiguous);
  EXPECT_LT(seat.report.placement.orientation.margin, 3.0);
}

}  // namespace
}  // namespace towerscan::engine
