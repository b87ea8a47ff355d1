// The habits every subcommand shares: --version, readable bounds, one status and one wording
// for a missing file or a directory, .svg names, the check's usage and its swapped-scan hint.
#include "engine/io/PlyWriter.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>
#include <string>

namespace towerscan::server {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(CliManners, VersionPrintsTheProjectVersion) {
  const testing::CommandRun run = testing::runTowerscan("--version", "&1");
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_TRUE(std::regex_match(run.out, std::regex("towerscan [0-9]+\\.[0-9]+\\.[0-9]+\n")))
      << run.out;
}

TEST(CliManners, RangeErrorsShowReadableBounds) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  const std::string a = (dir / "a.xyz").string();
  const testing::CommandRun run =
      testing::runTowerscan("check " + a + " " + a + " --tolerance-mm -5", "&1");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr("--tolerance-mm: must be at least 0 mm (got -5)"));
  EXPECT_LT(run.out.size(), 300U) << run.out;
  const testing::CommandRun threads = testing::runTowerscan("analyze " + a + " --threads -1", "&1");
  EXPECT_EQ(threads.exit_code, 2);
  EXPECT_THAT(threads.out, HasSubstr("must be at least 0 (got -1)"));
  EXPECT_THAT(threads.out, Not(HasSubstr("1.79769")));
}

TEST(CliManners, AMissingFileOrADirectoryReadsAlikeInEveryCommand) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  const std::string a = (dir / "a.xyz").string();
  const std::string missing = (dir / "missing.ply").string();
  const std::string folder = dir.path().string();
  for (const auto& [bad, message] :
       {std::pair{missing, missing + ": no such file"},
        std::pair{folder, folder + ": is a directory, not a scan file"}}) {
    for (const std::string& args :
         {"info " + bad, "analyze " + bad, "check " + bad + " " + a, "check " + a + " " + bad}) {
      const testing::CommandRun run = testing::runTowerscan(args, "&1");
      EXPECT_EQ(run.exit_code, 2) << args << "\n" << run.out;
      EXPECT_THAT(run.out, HasSubstr(message)) << args;
    }
  }
}

// A station manifest naming a file that is not there: the same status as a missing argument.
TEST(CliManners, AMissingStationFileOfAManifestIsUsageToo) {
  testing::TempDir dir;
  testing::writeFile(dir / "m.json", R"({"units": "m", "stations": [{"file": "gone.ptx"}]})");
  const testing::CommandRun run =
      testing::runTowerscan("analyze " + (dir / "m.json").string(), "&1");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_THAT(run.out, HasSubstr("gone.ptx does not exist"));
}

TEST(CliManners, SvgNamesEndInSvg) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  const std::string a = (dir / "a.xyz").string();
  for (const std::string& args :
       {"analyze " + a + " --svg faces", "check " + a + " " + a + " --svg check.png"}) {
    const testing::CommandRun run = testing::runTowerscan(args, "&1");
    EXPECT_EQ(run.exit_code, 2) << args;
    EXPECT_THAT(run.out, HasSubstr("an SVG picture's name ends in .svg")) << args;
  }
}

TEST(CliManners, CheckUsageShowsLowerScanAsRequired) {
  const testing::CommandRun run = testing::runTowerscan("check --help", "&1");
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_THAT(run.out, HasSubstr("check [OPTIONS] UPPER_SCAN LOWER_SCAN\n"));
  EXPECT_THAT(run.out, HasSubstr("UPPER_FILE... -- LOWER_FILE..."));
  EXPECT_THAT(run.out, Not(HasSubstr("[LOWER_SCAN")));
}

// Each synthetic scan sees only the face at the joint: given the wrong way round, the
// first scan has no upper face but a lower one, and the message says what to do.
TEST(CliManners, SwappedScansGetAHint) {
  testing::TempDir dir;
  engine::SynthParams synth;
  synth.points = 200'000;
  synth.seed = 3;
  synth.threads = 2;
  const engine::SynthPair pair = engine::synthesizePair(synth);
  engine::writePly(dir / "upper.ply", pair.upper.cloud);
  engine::writePly(dir / "lower.ply", pair.lower.cloud);
  const std::string lower = (dir / "lower.ply").string();
  const testing::CommandRun run = testing::runTowerscan(
      "check " + lower + " " + (dir / "upper.ply").string() + " --threads 2 -q", "&1");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_THAT(run.out, HasSubstr(lower + " has no upper end face (only a lower one): is it "
                                         "segment N+1? swap the two scans"));
}

}  // namespace
}  // namespace towerscan::server
