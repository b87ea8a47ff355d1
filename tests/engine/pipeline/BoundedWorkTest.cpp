// Bounded work per face (issue 14): the faces, contours and corners stages work on point
// sets that the section and the scanner bound, not the face's density. Counted, not timed:
// the same scan with its end face twice as dense must leave the counts within 20 %. The
// bounds are scaled down here with the face's spacing (a 2 mm cell saturates only at
// millions of face points; this face's points lie 10–20 mm apart, so the cell is 40 mm and
// the alphas follow), so that a scan small enough for a test already exceeds them.
#include "engine/contours/AlphaShape.h"
#include "engine/contours/ContourSample.h"
#include "engine/corners/LineFitCorners.h"
#include "engine/pipeline/Analyze.h"
#include "engine/planes/EndFaces.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <map>

namespace towerscan::engine {
namespace {

struct Counts {
  std::size_t face_points = 0;
  std::size_t faces_used = 0;
  std::size_t contour_used = 0;
  std::size_t corners_used = 0;
  Corners corners{};
};

// N+1's scan with its lower face `handheld` times as dense as the stations give.
SynthScan lowerScan(double handheld) {
  SynthParams synth;
  synth.points = 600'000;
  synth.seed = 5;
  synth.handheld_factor = handheld;
  return synthesizePair(synth).lower;
}

Counts stagesOn(const SynthScan& scan) {
  EndFaceParams fp;
  fp.threads = 2;
  fp.max_fit_points = 5'000;
  const EndFacesResult faces = extractEndFaces(scan.cloud, fp);
  EXPECT_TRUE(faces.lower.has_value());
  Counts out;
  if (!faces.lower) return out;
  const EndFace& face = *faces.lower;
  out.face_points = face.indices.size();
  out.faces_used = faces.points_used;

  const ContourSample sample = contourSample(face.plan_points_mm, {.cell_mm = 40.0});
  const ContourResult contour =
      multiscaleAlphaContour(sample.points_mm, {.alphas_mm = {100.0, 200.0}});
  out.contour_used = sample.points_mm.size();

  CornerInput input;
  input.frame = face.frame;
  input.plane = face.plane;
  input.outer_boundary_mm = contour.boundary_points_mm;
  input.cloud = &scan.cloud;
  input.body_side = 1;
  for (const auto& wall : faces.side_walls)
    input.wall_indices.insert(input.wall_indices.end(), wall.inliers.begin(), wall.inliers.end());
  LineFitParams lp;
  lp.max_wall_points = 30'000;
  const CornerResult corners = lineFitCorners(input, lp);
  out.corners_used = corners.points_used;
  out.corners = corners.corners;
  return out;
}

TEST(BoundedWork, TwiceAsDenseAFaceLeavesTheStagesPointCountsBounded) {
  const SynthScan sparse_scan = lowerScan(30.0);
  const SynthScan dense_scan = lowerScan(60.0);
  const Counts sparse = stagesOn(sparse_scan);
  const Counts dense = stagesOn(dense_scan);
  ASSERT_GT(static_cast<double>(dense.face_points), 1.8 * static_cast<double>(sparse.face_points));
  EXPECT_LT(static_cast<double>(dense.faces_used), 1.2 * static_cast<double>(sparse.faces_used));
  EXPECT_LT(static_cast<double>(dense.contour_used),
            1.2 * static_cast<double>(sparse.contour_used));
  EXPECT_LT(static_cast<double>(dense.corners_used),
            1.2 * static_cast<double>(sparse.corners_used));
  // The work is bounded, not skipped: both find the same corners.
  for (std::size_t c = 0; c < 4; ++c)
    EXPECT_LT((dense.corners[c].position_mm - sparse_scan.face.corners_mm[c]).norm(), 2.0) << c;
}

TEST(BoundedWork, AnalysisReportsThePointsEachStageUsed) {
  const SynthScan scan = lowerScan(8.0);
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis a = analyzeScan(scan.cloud, params, run);
  std::map<std::string, StageTiming> by_name;
  for (const auto& t : a.timings) by_name[t.stage] = t;
  ASSERT_TRUE(a.lower.has_value());
  const EndFaceParams defaults;
  const auto& faces = by_name["faces"];
  EXPECT_GT(faces.points_used, 0u);
  EXPECT_LE(faces.points_used, defaults.plane_sample_points + 2 * defaults.max_fit_points);
  EXPECT_GT(by_name["contours.lower"].points_used, 0u);
  EXPECT_LE(by_name["contours.lower"].points_used, by_name["contours.lower"].points_in);
  EXPECT_GT(by_name["corners.lower"].points_used, by_name["corners.lower"].points_in);
  EXPECT_LE(by_name["corners.lower"].points_used,
            by_name["corners.lower"].points_in + LineFitParams{}.max_wall_points);
}

}  // namespace
}  // namespace towerscan::engine
