#include "engine/io/ScanReader.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <string>

namespace towerscan::server {
namespace {

testing::CommandRun runTowerscan(const std::string& args) {
  return testing::runTowerscan(args, "&1");
}

std::string plyHeader(const std::filesystem::path& path) {
  const std::string bytes = testing::readFile(path);
  return bytes.substr(0, bytes.find("end_header"));
}

TEST(SynthCommand, SiteLikeOptionsReachTheTruth) {
  testing::TempDir dir;
  const auto out = dir / "site";
  const testing::CommandRun run = runTowerscan(
      "synth " + out.string() +
      " --points 30000 --seed 4 --dense-faces --upper-frame 147,0.8,3.3e6,-1.2e6,2e4 "
      "--lower-frame 33,1.5,52000,18000,6000,40 --lower-lying --upper-face-tilt 0.5,90 "
      "--lower-warp-mm 0.4 --twist-deg 0.1 --threads 2");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const auto truth = nlohmann::json::parse(testing::readFile(out / "truth.json"));
  const auto& params = truth.at("parameters");
  EXPECT_EQ(params.at("face_share"), 0.3);
  EXPECT_EQ(params.at("upper_frame").at("yaw_deg"), 147.0);
  EXPECT_EQ(params.at("lower_frame").at("tilt_azimuth_deg"), 40.0);
  EXPECT_TRUE(truth.at("lower").at("lying").get<bool>());
  EXPECT_TRUE(truth.at("separate_frames").get<bool>());
  EXPECT_EQ(truth.at("upper").at("design_to_scan").at("translation_mm").at(0), 3.3e6);
  EXPECT_GT(truth.at("upper").at("face").at("perpendicularity_mrad").get<double>(), 0.2);
  EXPECT_EQ(params.at("twist_deg"), 0.1);
  EXPECT_TRUE(truth.at("stack_twist_deg").is_number());
  const auto& seated = truth.at("seated");
  EXPECT_EQ(seated.at("corners").size(), 4U);
  EXPECT_EQ(seated.at("lower_to_upper").at("matrix_4x4").size(), 4U);
  // 100 mm cells along the plate ring (~840), the chamber walls and the ribs.
  EXPECT_GT(seated.at("gap_map").at("cells").size(), 800U);
  EXPECT_GE(seated.at("contact_ratio").get<double>(), 0.0);
  EXPECT_LE(seated.at("contact_ratio").get<double>(), 1.0);
  const auto share = truth.at("upper").at("points_by_surface").at("end_face").get<double>() /
                     truth.at("upper").at("points").get<double>();
  EXPECT_GT(share, 0.2);
  // A malformed frame is a usage error naming the option.
  const testing::CommandRun bad =
      runTowerscan("synth " + (dir / "bad").string() + " --points 20000 --upper-frame 1,2,3");
  EXPECT_NE(bad.exit_code, 0);
}

TEST(SynthCommand, WritesScansPtxAndAParseableTruth) {
  testing::TempDir dir;
  const auto out = dir / "pair";
  const testing::CommandRun run =
      runTowerscan("synth " + out.string() +
                   " --points 30000 --seed 3 --chamfer-mm 200 --yaw-deg 15 "
                   "--tilt-deg 2 --offset-mm 2.5e6 1.1e6 3e4 --noise-mm 0.5 "
                   "--outliers 0.05 --stations 2 --double --threads 2");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("upper.ply"), std::string::npos) << run.out;
  for (const char* name : {"upper.ply", "lower.ply", "upper.ptx", "lower.ptx", "truth.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / name)) << name;
  }
  const auto truth = nlohmann::json::parse(testing::readFile(out / "truth.json"));
  EXPECT_EQ(truth.at("format"), "towerscan-synth-truth");
  EXPECT_EQ(truth.at("upper").at("segment"), "N");
  EXPECT_EQ(truth.at("upper").at("file"), "upper.ply");
  EXPECT_EQ(truth.at("lower").at("segment"), "N+1");
  EXPECT_EQ(truth.at("lower").at("face").at("side"), "lower");
  EXPECT_EQ(truth.at("upper").at("stations").size(), 2U);
  EXPECT_EQ(truth.at("parameters").at("seed"), 3);
  EXPECT_EQ(truth.at("parameters").at("chamfer_mm"), 200.0);
  EXPECT_EQ(truth.at("upper").at("face").at("outline_mm").size(), 8U);
  const auto& corner = truth.at("upper").at("face").at("corners").at("bottom_left");
  EXPECT_NEAR(corner.at(0).get<double>(), 2.5e6, 1e4);
  ASSERT_EQ(truth.at("corner_errors").size(), 4U);
  for (const auto& e : truth.at("corner_errors")) {
    EXPECT_GE(e.at("error_mm").get<double>(), 5.0);
    EXPECT_LE(e.at("error_mm").get<double>(), 60.0);
  }
  const std::string header = plyHeader(out / "upper.ply");
  EXPECT_NE(header.find("binary_little_endian"), std::string::npos) << header;
  EXPECT_NE(header.find("property double x"), std::string::npos) << header;
  EXPECT_NE(header.find("element vertex " +
                        std::to_string(truth.at("upper").at("points").get<std::size_t>()) + "\n"),
            std::string::npos)
      << header;

  // Read back: the PLY holds the scan, the PTX (metres, per-station frames) the same points.
  const engine::ScanData ply = engine::readScan(out / "upper.ply");
  const engine::ScanData ptx = engine::readScan(out / "upper.ptx", {engine::Units::Metres, {}});
  ASSERT_EQ(ply.cloud.size(), truth.at("upper").at("points").get<std::size_t>());
  ASSERT_EQ(ptx.cloud.size(), ply.cloud.size());
  EXPECT_EQ(ptx.stations, 2U);
  const engine::Bounds a = engine::boundsOf(ply.cloud);
  const engine::Bounds b = engine::boundsOf(ptx.cloud);
  EXPECT_LT((a.min_mm - b.min_mm).norm(), 0.01);
  EXPECT_LT((a.max_mm - b.max_mm).norm(), 0.01);
}

TEST(SynthCommand, SameSeedWritesTheSameFiles) {
  testing::TempDir dir;
  ASSERT_EQ(runTowerscan("synth " + (dir / "a").string() + " --points 20000 --threads 1").exit_code,
            0);
  ASSERT_EQ(runTowerscan("synth " + (dir / "b").string() + " --points 20000 --threads 2").exit_code,
            0);
  EXPECT_EQ(testing::readFile(dir / "a" / "lower.ply"), testing::readFile(dir / "b" / "lower.ply"));
}

TEST(SynthCommand, BadOptionsExitWithOneAndAMessage) {
  testing::TempDir dir;
  const testing::CommandRun run =
      runTowerscan("synth " + (dir / "x").string() + " --points 20000 --outliers 0.9");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.out.find("outliers"), std::string::npos) << run.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "x" / "truth.json"));
}

}  // namespace
}  // namespace towerscan::server
