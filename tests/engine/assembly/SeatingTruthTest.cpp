// A small synthetic pair, each scan in a frame of its own, N's upper face tilted 0.5 mrad:
// the check's lean and perpendicularity against the generator's seated truth (SynthPair::seated,
// FaceTruth::perpendicularity_mrad). Loose bounds for 250k points; bench/seating_bench shows
// the figures at 1M points and on dense faces.
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Statistics.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/engine/assembly/SynthTruth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace towerscan::engine {
namespace {

constexpr double kBoundMrad = 0.3;

TEST(SeatingTruth, LeanAndPerpendicularityMatchTheSynthTruth) {
  SynthParams synth;
  synth.points = 250'000;
  synth.seed = 3;
  synth = ownFrames(synth, 3);
  synth.upper_face_tilt_mrad = 0.5;
  synth.upper_face_tilt_azimuth_deg = 30.0;
  const SynthPair pair = synthesizePair(synth);
  // The injected tilt is the truth's perpendicularity (the drawn deviations add to it).
  ASSERT_GT(pair.upper.face.perpendicularity_mrad, 0.3);

  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
  const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
  ASSERT_TRUE(upper.upper.has_value());
  ASSERT_TRUE(lower.lower.has_value());
  const AssemblyReport report =
      checkAssembly(*upper.upper, *lower.lower, {}, fixture::pairHints(pair, lower));

  EXPECT_NEAR(report.placement.lean_mrad, pair.seated.lean_mrad, kBoundMrad);
  EXPECT_NEAR(report.placement.lean_mm_at_top, pair.seated.lean_mm_at_top,
              kBoundMrad * 1e-3 * 6000.0);
  EXPECT_NEAR(report.joint.upper.perpendicularity_mrad, pair.upper.face.perpendicularity_mrad,
              kBoundMrad);
  EXPECT_NEAR(report.joint.lower.perpendicularity_mrad, pair.lower.face.perpendicularity_mrad,
              kBoundMrad);
}

TEST(SeatingTruth, DenseFlatFacesSeatInContactWithSmallGaps) {
  // Flat faces in truth (every truth gap 0, contact 1): before rim slivers were kept out and
  // the support taken at d − 3u, N+1 rested on biased and noisy cells, 0.5 mm too high.
  SynthParams synth;
  synth.points = 2'000'000;
  synth.seed = 1;
  synth = denseFaces(ownFrames(synth, 1));
  synth.upper_face_tilt_mrad = 0.5;
  const SynthPair pair = synthesizePair(synth);
  ASSERT_NEAR(pair.seated.max_gap_mm, 0.0, 1e-3);
  ASSERT_NEAR(pair.seated.contact_ratio_cells, 1.0, 1e-12);
  const Execution run{.threads = 2};
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, {}, run);
  const ScanAnalysis lower = analyzeScan(pair.lower.cloud, {}, run);
  ASSERT_TRUE(upper.upper.has_value());
  ASSERT_TRUE(lower.lower.has_value());
  const AssemblyReport report =
      checkAssembly(*upper.upper, *lower.lower, {}, fixture::pairHints(pair, lower));
  std::vector<double> gaps;
  for (const GapCell& g : report.joint.gap_map)
    if (g.has_verdict) gaps.push_back(std::abs(g.gap_mm));
  ASSERT_GT(gaps.size(), 300U);
  EXPECT_LT(quantile(gaps, 0.5), 0.05);
  EXPECT_LT(quantile(gaps, 0.95), 0.2);
  EXPECT_GT(report.joint.contact_ratio, 0.95);
  EXPECT_NEAR(report.placement.lean_mrad, pair.seated.lean_mrad, 0.1);
}

}  // namespace
}  // namespace towerscan::engine
