// A segment lying on its side (issue 13): its axis and end faces are found (EndFacesTest), its
// inner plates seen through the open end are not taken for outer walls, and its corners come
// from the face's plate ring; with its outer walls out of view they are not trusted to what a
// check needs, so the analysis refuses it with the reason (docs/METHODS.md, docs/ACCURACY.md).
#include "engine/core/Error.h"
#include "engine/pipeline/Analyze.h"
#include "engine/planes/EndFaces.h"
#include "engine/preprocess/Denoise.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <algorithm>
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
    EXPECT_EQ(e.stage(), "corners");
    EXPECT_EQ(e.kind(), ErrorKind::Unsupported);
    EXPECT_NE(e.message().find("lies on its side (axis 90° from vertical) with outer walls out of "
                               "view"),
              std::string::npos)
        << e.message();
    EXPECT_NE(e.message().find("not trusted"), std::string::npos) << e.message();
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

// Through the open end the inner plate surfaces are the outermost walls in view; the face's
// plate ring beyond them shows them, so no wall kept lies inside the true section (before the
// check, all four were the inner surfaces, 60 mm inside).
TEST(AnalyzeLying, TheInnerPlatesSeenThroughTheOpenEndAreNotTakenForOuterWalls) {
  const SynthPair pair = pairOf(true, false);
  // The cloud the face stage sees in analyzeScan: denoised as it denoises.
  const AnalysisParams analysis;
  VoxelParams voxel{.leaf_mm = analysis.voxel.min_leaf_mm, .threads = 2};
  if (const LeafChoice leaf = leafForVoxelBudget(pair.upper.cloud, analysis.voxel);
      leaf.leaf_mm > voxel.leaf_mm) {
    voxel.leaf_mm = leaf.leaf_mm;
    voxel.min_typical_share = analysis.voxel.min_typical_share;
  }
  const VoxelResult voxels = voxelDownsample(pair.upper.cloud, voxel);
  DenoiseParams denoising = analysis.denoising;
  denoising.threads = 2;
  const DenoiseResult kept = denoise(voxels.cloud, denoising);
  const Cloud cloud = selectPoints(pair.upper.cloud, expandToInput(voxels, kept.kept, 2));
  EndFaceParams params = analysis.faces;
  params.threads = 2;
  const EndFacesResult faces = extractEndFaces(cloud, params);
  ASSERT_TRUE(faces.lying);
  for (const DetectedPlane& wall : faces.side_walls) {
    double beyond = -1e9;
    for (const auto& corner : pair.upper.face.corners_mm)
      beyond = std::max(beyond, wall.plane.signedDistance(corner));
    EXPECT_LT(std::abs(beyond), 10.0)
        << "a wall with the section's corners " << beyond << " mm beyond it";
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
