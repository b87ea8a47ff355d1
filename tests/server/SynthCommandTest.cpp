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
