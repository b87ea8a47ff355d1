#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace towerscan::engine {
namespace {

// The face sample for pictures: bounded, evenly spread over the face, in its plan frame.
TEST(FaceSample, BoundedEvenSampleOfTheFacePointsInThePlanFrame) {
  SynthParams synth;
  synth.points = 200'000;
  synth.seed = 1;
  const SynthPair pair = synthesizePair(synth);
  AnalysisParams params;
  const Execution run{.threads = 2};
  params.face_sample_points = 300;
  const ScanAnalysis analysis = analyzeScan(pair.upper.cloud, params, run);
  ASSERT_TRUE(analysis.upper.has_value());
  const FaceAnalysis& face = *analysis.upper;
  ASSERT_GT(face.face_points, 2u * params.face_sample_points);
  EXPECT_LE(face.sample_mm.size(), params.face_sample_points);
  EXPECT_GE(face.sample_mm.size(), params.face_sample_points / 2);

  // Inside the corners' box (plus the scan noise) and spread over all of it.
  Eigen::Vector2d lo = face.corners[0].plan_mm;
  Eigen::Vector2d hi = lo;
  for (const auto& c : face.corners) {
    lo = lo.cwiseMin(c.plan_mm);
    hi = hi.cwiseMax(c.plan_mm);
  }
  double min_x = 1e9, max_x = -1e9;
  for (const auto& p : face.sample_mm) {
    const Eigen::Vector2d q = p.cast<double>();
    EXPECT_TRUE((q.array() > lo.array() - 50.0).all() && (q.array() < hi.array() + 50.0).all())
        << q.transpose();
    min_x = std::min(min_x, static_cast<double>(p.x()));
    max_x = std::max(max_x, static_cast<double>(p.x()));
  }
  EXPECT_GT(max_x - min_x, 0.8 * face.length_mm);

  params.face_sample_points = 0;
  EXPECT_TRUE(analyzeScan(pair.upper.cloud, params, run).upper->sample_mm.empty());
}

}  // namespace
}  // namespace towerscan::engine
