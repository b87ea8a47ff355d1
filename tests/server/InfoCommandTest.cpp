#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace towerscan::server {
namespace {

testing::CommandRun info(const std::string& args, const std::string& stderr_to = "/dev/null") {
  return testing::runTowerscan("info " + args, stderr_to);
}

struct Expected {
  const char* file;
  const char* format;
  std::size_t points;
};

class InfoOnRealScans : public ::testing::TestWithParam<Expected> {};

// Point counts from shared/data/real/expected.json.
TEST_P(InfoOnRealScans, JsonHasTheExpectedPointCount) {
  const Expected& expected = GetParam();
  const testing::CommandRun run =
      info((testing::realDataDir() / expected.file).string() + " --units m --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json.at("format"), expected.format);
  EXPECT_EQ(json.at("points"), expected.points);
  EXPECT_EQ(json.at("stations"), 1);
  EXPECT_TRUE(json.at("warnings").is_array());
  ASSERT_EQ(json.at("bbox_mm").at("min").size(), 3U);
  ASSERT_EQ(json.at("bbox_mm").at("max").size(), 3U);
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_LE(json["bbox_mm"]["min"][a].get<double>(), json["bbox_mm"]["max"][a].get<double>());
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, InfoOnRealScans,
    ::testing::Values(Expected{"mOSD_learn5_boxes.pcd", "pcd", 199001},
                      Expected{"mOSD_test16_stacked_boxes.pcd", "pcd", 187775},
                      Expected{"pcl_office1.pcd", "pcd", 254456},
                      Expected{"pcl_pairwise_capture0001.pcd", "pcd", 249647},
                      Expected{"pcl_room_scan1.pcd", "pcd", 112586},
                      Expected{"pdal_sample_c.las", "las", 14408},
                      Expected{"pdal_1.2-with-color_FORMAT-ONLY.ptx", "ptx", 1065},
                      Expected{"pumpAVisualReferenceImage.e57", "e57", 155201}));

TEST(InfoCommand, OrganisedPcdWarnsAboutNanPoints) {
  const testing::CommandRun run =
      info((testing::realDataDir() / "pcl_office1.pcd").string() + " --json");
  ASSERT_EQ(run.exit_code, 0);
  const auto json = nlohmann::json::parse(run.out);
  // Its VIEWPOINT (a half turn about x) draws a second warning: the points are kept as stored.
  const auto& warnings = json.at("warnings");
  ASSERT_EQ(warnings.size(), 2U);
  EXPECT_NE(warnings[0].get<std::string>().find("dropped 52744 of 307200"), std::string::npos);
  EXPECT_NE(warnings[1].get<std::string>().find("VIEWPOINT"), std::string::npos);
  // mm by default: the office spans metres, so the bounds are thousands of units.
  EXPECT_NEAR(json["bbox_mm"]["max"][2].get<double>(), 5.3640, 1e-3);
}

TEST(InfoCommand, TextOutputNamesFormatAndPoints) {
  const testing::CommandRun run = info((testing::realDataDir() / "pdal_sample_c.las").string());
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_NE(run.out.find("format:    las"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("points:    14408"), std::string::npos) << run.out;
}

TEST(InfoCommand, BadFilesAndUsage) {
  testing::TempDir dir;
  testing::writeFile(dir / "bad.ply", "ply\nformat ascii 1.0\nend_header\n");
  const std::string err = (dir / "err.txt").string();
  const testing::CommandRun bad = info((dir / "bad.ply").string(), err);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(testing::readFile(err).rfind("towerscan info: io.ply: ", 0), 0U)
      << testing::readFile(err);
  EXPECT_EQ(info((dir / "missing.las").string()).exit_code, 1);
  EXPECT_EQ(info((dir / "bad.ply").string() + " --units km").exit_code, 2);
  EXPECT_EQ(info("").exit_code, 2);
}

}  // namespace
}  // namespace towerscan::server
