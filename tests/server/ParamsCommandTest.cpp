// --param and --seed on analyze and check: each value reaches its stage and is echoed in the
// report's method.
#include "engine/io/PlyWriter.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

namespace towerscan::server {
namespace {

/// Writes upper.ply and lower.ply; returns upper.ply.
std::string writeUpper(const testing::TempDir& dir) {
  engine::SynthParams synth;
  synth.points = 300'000;
  synth.seed = 3;
  synth.threads = 2;
  const engine::SynthPair pair = engine::synthesizePair(synth);
  engine::writePly(dir / "lower.ply", pair.lower.cloud);
  engine::writePly(dir / "upper.ply", pair.upper.cloud);
  return (dir / "upper.ply").string();
}

nlohmann::json analyze(const std::string& scan, const std::string& options) {
  const testing::CommandRun run =
      testing::runTowerscan("analyze " + scan + " --threads 2 --json " + options);
  EXPECT_EQ(run.exit_code, 0) << run.out;
  return nlohmann::json::parse(run.out);
}

TEST(ParamsCommand, ADenoiseAndAFaceParameterReachTheirStagesAndAreEchoed) {
  testing::TempDir dir;
  const std::string scan = writeUpper(dir);
  const nlohmann::json plain = analyze(scan, "");
  const nlohmann::json set = analyze(scan,
                                     "--param denoising.ground.enabled=false "
                                     "--param faces.face_tolerance_mm=0.5 --seed 7");
  const nlohmann::json& method = set.at("method");
  EXPECT_EQ(method.at("denoising").at("ground").at("enabled"), false);
  EXPECT_EQ(method.at("faces").at("face_tolerance_mm"), 0.5);
  EXPECT_EQ(method.at("seed"), 7);
  EXPECT_EQ(plain.at("method").at("denoising").at("ground").at("enabled"), true);
  EXPECT_EQ(plain.at("method").at("faces").at("face_tolerance_mm"), 0.0);
  EXPECT_EQ(plain.at("method").at("seed"), 1);
  // The ground the default run removes is kept; a face slab of ±0.5 mm holds fewer points
  // than the default 3 × rms (1 mm scan noise).
  EXPECT_GT(set.at("kept_points").get<std::size_t>(), plain.at("kept_points").get<std::size_t>());
  EXPECT_LT(set.at("upper").at("face_points").get<std::size_t>(),
            plain.at("upper").at("face_points").get<std::size_t>());
}

TEST(ParamsCommand, CheckTakesTheParametersToo) {
  testing::TempDir dir;
  const std::string scan = writeUpper(dir);
  const nlohmann::json plain = analyze(scan, "");
  const testing::CommandRun run =
      testing::runTowerscan("check " + scan + " " + (dir / "lower.ply").string() +
                            " --mode site --threads 2 --json --param faces.face_tolerance_mm=0.5");
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.out;
  const nlohmann::json check = nlohmann::json::parse(run.out);
  EXPECT_EQ(check.at("method").at("faces").at("face_tolerance_mm"), 0.5);
  EXPECT_LT(check.at("upper").at("face_points").get<std::size_t>(),
            plain.at("upper").at("face_points").get<std::size_t>());
}

TEST(ParamsCommand, AnUnknownNameOrABadValueIsAUsageError) {
  testing::TempDir dir;
  const std::string scan = (dir / "a.ply").string();
  testing::writeFile(scan, "not read: the options are refused first");
  for (const auto& [option, message] :
       {std::pair{"--param faces.band=80", "no analysis parameter \"faces.band\""},
        std::pair{"--param faces.band_mm=wide", "faces.band_mm: \"wide\" is not a number"},
        std::pair{"--param faces.min_face_points=-3", "is not a whole number"},
        std::pair{"--param denoise=yes", "is not true or false"},
        std::pair{"--param faces.band_mm", "is not NAME=VALUE"}}) {
    const testing::CommandRun run = testing::runTowerscan("analyze " + scan + " " + option, "&1");
    EXPECT_EQ(run.exit_code, 2) << option << ": " << run.out;
    EXPECT_NE(run.out.find(message), std::string::npos) << option << ": " << run.out;
  }
}

}  // namespace
}  // namespace towerscan::server
