// A segment lying on its side (issue 13): its axis and end faces are found (EndFacesTest),
// but its corners are not yet trusted, so the analysis refuses it with the reason rather
// than report corners 25-85 mm off (docs/METHODS.md, docs/PERFORMANCE.md).
#include "engine/core/Error.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <string>

namespace towerscan::engine {
namespace {

SynthPair pairOf(bool upper_lying, bool dense_faces) {
  SynthParams sp;
  sp.points = 300'000;
  sp.seed = 6;
  sp.upper_lying = upper_lying;
  sp.threads = 2;
  return synthesizePair(dense_faces ? denseFaces(sp) : sp);
}

void expectRefusedAsLying(const Cloud& cloud, const AnalysisParams& params) {
  try {
    (void)analyzeScan(cloud, params, {.threads = 2});
    ADD_FAILURE() << "a lying segment was analysed, its corners untrusted";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "faces");
    EXPECT_EQ(e.kind(), ErrorKind::Unsupported);
    EXPECT_NE(e.message().find("lies on its side (axis 90° from vertical)"), std::string::npos)
        << e.message();
    EXPECT_NE(e.message().find("not yet trusted"), std::string::npos) << e.message();
  }
}

TEST(AnalyzeLying, ALyingSegmentIsRefusedWithTheReasonWithOrWithoutAnUpHint) {
  for (const bool dense : {false, true}) {
    const SynthPair pair = pairOf(true, dense);
    ASSERT_TRUE(pair.upper.lying);
    AnalysisParams params;
    expectRefusedAsLying(pair.upper.cloud, params);
    params.faces.axis.up_hint = pair.upper.face.axis;
    expectRefusedAsLying(pair.upper.cloud, params);
  }
}

TEST(AnalyzeLying, TheSameSegmentStandingIsAnalysed) {
  const SynthPair pair = pairOf(false, false);
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis a = analyzeScan(pair.upper.cloud, params, run);
  ASSERT_TRUE(a.upper.has_value());
  for (const CornerName c : kCornerNames) {
    const auto i = static_cast<std::size_t>(c);
    EXPECT_LT((a.upper->corners[i].position_mm - pair.upper.face.corners_mm[i]).norm(), 2.0)
        << cornerLabel(c);
  }
}

}  // namespace
}  // namespace towerscan::engine
