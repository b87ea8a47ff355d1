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

// Point counts from tests/data/real/expected.json.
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
  // mm by default: the office spans metres, so its numbers are 1000 times too small and the
  // first warning says so. Its VIEWPOINT (a half turn about x) draws the last one: the points
  // are kept as stored.
  const auto& warnings = json.at("warnings");
  ASSERT_EQ(warnings.size(), 3U);
  EXPECT_NE(warnings[0].get<std::string>().find("give --units m"), std::string::npos) << warnings;
  EXPECT_NE(warnings[1].get<std::string>().find("dropped 52744 of 307200"), std::string::npos);
  EXPECT_NE(warnings[2].get<std::string>().find("VIEWPOINT"), std::string::npos);
  EXPECT_EQ(json.at("units"), "mm");
  EXPECT_NEAR(json["bbox_mm"]["max"][2].get<double>(), 5.3640, 1e-3);
  const testing::CommandRun metres =
      info((testing::realDataDir() / "pcl_office1.pcd").string() + " --units m --json");
  ASSERT_EQ(metres.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(metres.out).at("warnings").size(), 2U) << metres.out;
}

// A metre file read as mm: the text output warns first, naming the likely unit and the fix.
TEST(InfoCommand, WarnsFirstAboutAnImplausibleSize) {
  const testing::CommandRun run = info((testing::realDataDir() / "pdal_sample_c.las").string());
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out.rfind("warning:   read as millimetres, the scan is 83.4 mm across at most, "
                          "too small for a tower segment (200 mm to 1 km): its numbers look like "
                          "metres (83.4 m); if so, give --units m\n",
                          0),
            0U)
      << run.out;
  EXPECT_NE(run.out.find("units:     mm (the format's default"), std::string::npos) << run.out;
  const testing::CommandRun metres =
      info((testing::realDataDir() / "pdal_sample_c.las").string() + " --units m");
  EXPECT_EQ(metres.out.find("warning:"), std::string::npos) << metres.out;
}

// PTX is metres by its format: info prints its extent in mm of metres, not of the numbers.
TEST(InfoCommand, ReadsPtxAsMetres) {
  const testing::CommandRun run =
      info((testing::realDataDir() / "pdal_1.2-with-color_FORMAT-ONLY.ptx").string() + " --json");
  ASSERT_EQ(run.exit_code, 0);
  const auto doc = nlohmann::json::parse(run.out);
  EXPECT_EQ(doc.at("units"), "m");
  const double x = doc["bbox_mm"]["max"][0].get<double>() - doc["bbox_mm"]["min"][0].get<double>();
  EXPECT_GT(x, 1000.0) << run.out;
}

TEST(InfoCommand, TextOutputNamesFormatAndPoints) {
  const testing::CommandRun run = info((testing::realDataDir() / "pdal_sample_c.las").string());
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_NE(run.out.find("format:    las"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("points:    14408"), std::string::npos) << run.out;
}

TEST(InfoCommand, PrintsTheScannerPositionsOfAPtxFile) {
  testing::TempDir dir;
  // Two stations, the second's scanner at (10, 20, 1) m (the 4x4's last row).
  testing::writeFile(dir / "two.ptx",
                     "1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                     "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
                     "1 2 3 0.5\n"
                     "1\n1\n10 20 1\n1 0 0\n0 1 0\n0 0 1\n"
                     "1 0 0 0\n0 1 0 0\n0 0 1 0\n10 20 1 1\n"
                     "1 0 0 0.5\n");
  const testing::CommandRun text = info((dir / "two.ptx").string() + " --units m");
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("station 1: [0.000, 0.000, 0.000] mm"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("station 2: [10000.000, 20000.000, 1000.000] mm"), std::string::npos)
      << text.out;
  const testing::CommandRun json = info((dir / "two.ptx").string() + " --units m --json");
  ASSERT_EQ(json.exit_code, 0);
  const auto doc = nlohmann::json::parse(json.out);
  EXPECT_EQ(doc.at("station_origins_mm"),
            nlohmann::json::parse("[[0, 0, 0], [10000, 20000, 1000]]"));

  const testing::CommandRun las =
      info((testing::realDataDir() / "pdal_sample_c.las").string() + " --json");
  ASSERT_EQ(las.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(las.out).at("station_origins_mm"), nlohmann::json::array());
}

TEST(InfoCommand, BadFilesAndUsage) {
  testing::TempDir dir;
  testing::writeFile(dir / "bad.ply", "ply\nformat ascii 1.0\nend_header\n");
  const std::string err = (dir / "err.txt").string();
  const testing::CommandRun bad = info((dir / "bad.ply").string(), err);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(testing::readFile(err).rfind("towerscan info: io.ply: ", 0), 0U)
      << testing::readFile(err);
  EXPECT_EQ(info((dir / "missing.las").string()).exit_code, 2);
  EXPECT_EQ(info((dir / "bad.ply").string() + " --units km").exit_code, 2);
  EXPECT_EQ(info("").exit_code, 2);
}

}  // namespace
}  // namespace towerscan::server
