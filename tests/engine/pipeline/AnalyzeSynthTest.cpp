#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

/// The looser test bound; bench/accuracy_bench shows the tight figures at 1M points.
constexpr double kBoundMm = 2.0;

/// 300k points per scan keep the test quick; the scene is otherwise the default one.
SynthParams testPair(std::uint64_t seed) {
  SynthParams synth;
  synth.points = 300'000;
  synth.seed = seed;
  return synth;
}

void expectPairMatchesTruth(const SynthParams& synth) {
  const SynthPair pair = synthesizePair(synth);
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
  const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
  ASSERT_TRUE(upper.upper.has_value());
  ASSERT_TRUE(lower.lower.has_value());
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_LT((upper.upper->corners[i].position_mm - pair.upper.face.corners_mm[i]).norm(),
              kBoundMm)
        << "upper " << cornerLabel(c);
    EXPECT_LT((lower.lower->corners[i].position_mm - pair.lower.face.corners_mm[i]).norm(),
              kBoundMm)
        << "lower " << cornerLabel(c);
  }
  EXPECT_NEAR(upper.upper->length_mm, pair.upper.face.length_mm, kBoundMm);
  EXPECT_NEAR(upper.upper->width_mm, pair.upper.face.width_mm, kBoundMm);

  // The synthetic pair is generated stacked, in one frame: site mode compares as it lies.
  AssemblyParams site;
  site.mode = PlacementMode::Site;
  const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, site);
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_NEAR(report.pairs[i].error_mm, pair.errors[i].error_mm, kBoundMm) << cornerLabel(c);
    EXPECT_LT((report.pairs[i].delta_mm - pair.errors[i].delta_mm).norm(), kBoundMm)
        << cornerLabel(c);
  }
  EXPECT_NEAR(report.max_error_mm, pair.max_error_mm, kBoundMm);
  EXPECT_EQ(report.within_tolerance, pair.max_error_mm <= 10.0);
}

TEST(AnalyzeSynth, SharpPairCornersAndErrorsMatchTruth) {
  expectPairMatchesTruth(testPair(2));
}

TEST(AnalyzeSynth, ChamferedTurnedTiltedFarPairCornersAndErrorsMatchTruth) {
  SynthParams synth = testPair(4);
  synth = chamferedTurnedTiltedOffset(synth);
  expectPairMatchesTruth(synth);
}

}  // namespace
}  // namespace towerscan::engine
