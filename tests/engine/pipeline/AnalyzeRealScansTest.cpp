// The real public scans (tests/data/real) are rooms and boxes, not tower segments:
// the whole analysis must either find faces with four finite, square-ish corners or
// refuse with an Error naming its stage, never crash nor make corners up.

#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "engine/pipeline/Analyze.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <set>

namespace towerscan::engine {
namespace {

class AnalyzeRealScans : public ::testing::TestWithParam<std::string> {};

TEST_P(AnalyzeRealScans, FindsFacesOrRefusesNamingTheStage) {
  const ScanData scan = readScan(testing::realDataDir() / GetParam(), {.units = Units::Metres});
  AnalysisParams params;
  const Execution run{.threads = 2};
  try {
    const ScanAnalysis analysis = analyzeScan(scan.cloud, params, run);
    EXPECT_TRUE(analysis.upper || analysis.lower);
    for (const auto* face : {&analysis.upper, &analysis.lower}) {
      if (!face->has_value()) continue;
      EXPECT_GT((*face)->length_mm, 0.0);
      EXPECT_GT((*face)->width_mm, 0.0);
      for (const Corner& c : (*face)->corners) EXPECT_TRUE(c.position_mm.allFinite());
    }
  } catch (const Error& e) {
    const std::set<std::string> stages = {"preprocess", "preprocess.denoise", "preprocess.voxel",
                                          "faces",      "contours",           "corners"};
    EXPECT_TRUE(stages.contains(e.stage())) << e.what();
    EXPECT_FALSE(e.message().empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Scans, AnalyzeRealScans,
                         ::testing::Values("mOSD_learn5_boxes.pcd", "mOSD_test16_stacked_boxes.pcd",
                                           "pcl_room_scan1.pcd"));

}  // namespace
}  // namespace towerscan::engine
