#include "engine/io/PlyWriter.h"
#include "engine/io/XyzWriter.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <regex>
#include <sstream>
#include <string>

namespace towerscan::server {
namespace {

/// A synthetic pair written as upper.ply / lower.ply (as `towerscan synth` names them),
/// the default scene at 300k points with corner errors of 20–60 mm (out of the default
/// 10 mm tolerance).
engine::SynthPair writePair(const testing::TempDir& dir) {
  engine::SynthParams synth;
  synth.points = 300'000;
  synth.seed = 2;
  synth.next_min_error_mm = 20.0;
  synth.next_max_error_mm = 60.0;
  synth.threads = 2;
  engine::SynthPair pair = engine::synthesizePair(synth);
  engine::writePly(dir / "upper.ply", pair.upper.cloud);
  engine::writePly(dir / "lower.ply", pair.lower.cloud);
  return pair;
}

TEST(CheckCommand, JsonReportMatchesTruthAndExitsThreeOutOfTolerance) {
  testing::TempDir dir;
  const engine::SynthPair pair = writePair(dir);
  // The synthetic pair is generated stacked, in one frame: site mode compares it as it lies.
  const testing::CommandRun run =
      testing::runTowerscan("check " + (dir / "upper.ply").string() + " " +
                            (dir / "lower.ply").string() + " --threads 2 --mode site --json");
  ASSERT_EQ(run.exit_code, 3) << run.out;
  const auto doc = nlohmann::json::parse(run.out);
  ASSERT_EQ(doc.at("pairs").size(), 4U);
  for (std::size_t c = 0; c < 4; ++c) {
    const auto& p = doc["pairs"][c];
    EXPECT_EQ(p.at("corner"), std::string(engine::cornerLabel(engine::kCornerNames[c])));
    EXPECT_NEAR(p.at("error_mm").get<double>(), pair.errors[c].error_mm, 2.0);
    EXPECT_NEAR(p.at("dx_mm").get<double>(), pair.errors[c].delta_mm.x(), 2.0);
    const auto& corner =
        doc["upper"]["corners"][std::string(engine::cornerLabel(engine::kCornerNames[c]))];
    EXPECT_NEAR(corner[0].get<double>(), pair.upper.face.corners_mm[c].x(), 2.0);
  }
  EXPECT_FALSE(doc.at("within_tolerance").get<bool>());
  EXPECT_EQ(doc.at("tolerance_mm").get<double>(), 10.0);
  EXPECT_TRUE(doc.at("best_fit").at("residuals_mm").contains("top_left"));
  EXPECT_TRUE(doc.at("timings_ms").contains("upper_scan.faces"));
  EXPECT_EQ(doc["upper"]["scan"], (dir / "upper.ply").string());
  EXPECT_EQ(doc["placement"]["mode"], "site");
  EXPECT_TRUE(doc["placement"]["rule"].is_null());
}

TEST(CheckCommand, SeatsByDefaultAndTakesTheRuleGapAndHints) {
  testing::TempDir dir;
  const engine::SynthPair pair = writePair(dir);
  const Eigen::Vector3d x = pair.design_to_scan.linear() * Eigen::Vector3d::UnitX();
  const std::string hint =
      std::to_string(x.x()) + "," + std::to_string(x.y()) + "," + std::to_string(x.z());
  const testing::CommandRun run = testing::runTowerscan(
      "check " + (dir / "upper.ply").string() + " " + (dir / "lower.ply").string() +
      " --threads 2 --json --rule minimax --gap-mm 0.8 --upper-design-x " + hint +
      " --lower-design-x " + hint);
  ASSERT_NE(run.exit_code, 1) << run.out;
  const auto doc = nlohmann::json::parse(run.out);
  EXPECT_EQ(doc["placement"]["mode"], "seated");
  EXPECT_EQ(doc["placement"]["rule"], "minimax_corners");
  EXPECT_EQ(doc["joint"]["contact_gap_mm"].get<double>(), 0.8);
  EXPECT_EQ(doc["placement"]["orientation"]["chosen_deg"].get<double>(), 0.0);
  // Each error is the norm of its in-plane step and its gap.
  for (const auto& p : doc["pairs"]) {
    const double in_plane = p["in_plane_mm"].get<double>();
    const double gap = p["gap_mm"].get<double>();
    EXPECT_NEAR(p["error_mm"].get<double>(), std::hypot(in_plane, gap), 1e-6);
  }
  const testing::CommandRun bad =
      testing::runTowerscan("check " + (dir / "upper.ply").string() + " " +
                            (dir / "lower.ply").string() + " --upper-design-x 1,2");
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
}

TEST(CheckCommand, WithinALargeToleranceExitsZero) {
  testing::TempDir dir;
  (void)writePair(dir);
  const testing::CommandRun run =
      testing::runTowerscan("check " + (dir / "upper.ply").string() + " " +
                            (dir / "lower.ply").string() + " --threads 2 --tolerance-mm 100");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("WITHIN TOLERANCE"), std::string::npos) << run.out;
}

TEST(CheckCommand, BadInputFailsWithOneAndUsageWithTwo) {
  testing::TempDir dir;
  testing::writeFile(dir / "empty.xyz", "");
  testing::writeFile(dir / "tiny.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  EXPECT_EQ(testing::runTowerscan("check " + (dir / "tiny.xyz").string() + " " +
                                  (dir / "tiny.xyz").string())
                .exit_code,
            1);
  EXPECT_EQ(testing::runTowerscan("analyze " + (dir / "empty.xyz").string()).exit_code, 1);
  EXPECT_EQ(testing::runTowerscan("check " + (dir / "tiny.xyz").string()).exit_code, 2);
  EXPECT_EQ(
      testing::runTowerscan("analyze " + (dir / "tiny.xyz").string() + " --method nope").exit_code,
      2);
  EXPECT_EQ(testing::runTowerscan("analyze " + (dir / "missing.ply").string()).exit_code, 2);
}

// README's first try (a synth pair, then check): each warning is one a user can act on, and
// its numbers are rounded. Each scan sees only the face at the joint, which is no warning.
TEST(CheckCommand, TheDemoPairPrintsOnlyActionableWarnings) {
  testing::TempDir dir;
  const std::string pair = (dir / "pair").string();
  ASSERT_EQ(testing::runTowerscan("synth " + pair + " --points 1000000 --seed 1 -q").exit_code, 0);
  // The synthetic pair is generated stacked, in one frame: site mode compares it as it lies
  // (seated, the check adds its own warnings: an ambiguous turn without hints, and more).
  const testing::CommandRun run = testing::runTowerscan("check " + pair + "/upper.ply " + pair +
                                                        "/lower.ply --threads 2 --mode site -q");
  ASSERT_EQ(run.exit_code, 3) << run.out;
  std::vector<std::string> warnings;
  std::istringstream lines(run.out);
  for (std::string line; std::getline(lines, line);) {
    // The check's own (assembly: the nominal height of the lean, gap cells without a
    // verdict) are about the joint, not the scans; these are the scans' and faces'.
    if (line.starts_with("warning: ") && !line.starts_with("warning: assembly: "))
      warnings.push_back(line);
  }
  EXPECT_LE(warnings.size(), 2U) << run.out;
  const std::regex long_decimal("[0-9]+\\.[0-9]{3,}");
  for (const auto& w : warnings) {
    EXPECT_EQ(w.find("end face:"), std::string::npos) << w;
    EXPECT_EQ(w.find("in no triangle"), std::string::npos) << w;
    EXPECT_FALSE(std::regex_search(w, long_decimal)) << w;
    EXPECT_NE(w.find("scan the end face denser"), std::string::npos) << w;
  }
}

// A pair written in metres but read as mm (the default for XYZ): both commands fail first on
// the units, naming the fix, not in a stage the tiny numbers upset.
TEST(CheckCommand, MetreFilesReadAsMillimetresFailOnTheUnits) {
  testing::TempDir dir;
  const engine::SynthPair pair = writePair(dir);
  engine::writeXyz(dir / "upper.xyz", pair.upper.cloud,
                   {.units = engine::Units::Metres, .decimals = 6});
  engine::writeXyz(dir / "lower.xyz", pair.lower.cloud,
                   {.units = engine::Units::Metres, .decimals = 6});
  const std::string upper = (dir / "upper.xyz").string();
  const std::string lower = (dir / "lower.xyz").string();
  for (const std::string& args : {"analyze " + upper, "check " + upper + " " + lower}) {
    const testing::CommandRun run = testing::runTowerscan(args + " --threads 2", "&1");
    EXPECT_EQ(run.exit_code, 1) << run.out;
    EXPECT_NE(run.out.find(": units: " + upper + ": read as millimetres, the scan is "),
              std::string::npos)
        << run.out;
    EXPECT_NE(run.out.find("its numbers look like metres"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("if so, give --units m"), std::string::npos) << run.out;
    EXPECT_EQ(run.out.find("denoise"), std::string::npos) << run.out;
  }
  const testing::CommandRun metres =
      testing::runTowerscan("analyze " + upper + " --units m --threads 2", "&1");
  EXPECT_EQ(metres.exit_code, 0) << metres.out;
}

}  // namespace
}  // namespace towerscan::server
