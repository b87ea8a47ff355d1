// `towerscan synth-tower` then `towerscan erect --json` on its scans: the pinned shape, the
// truth's top within loose bounds (small scans), a missing scan breaking the chain, and usage.
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>
#include <string>

namespace towerscan::server {
namespace {

testing::CommandRun runTowerscan(const std::string& args) {
  return testing::runTowerscan(args, "&1");
}

std::string erectArgs(const std::filesystem::path& dir, const nlohmann::json& truth) {
  std::ostringstream args;
  args << "erect --json --threads 2";
  for (const auto& f : truth.at("segments")) args << ' ' << (dir / f.get<std::string>()).string();
  args.precision(17);
  for (const auto& x : truth.at("design_x")) {
    args << " --design-x " << x[0].get<double>() << ',' << x[1].get<double>() << ','
         << x[2].get<double>();
  }
  return args.str();
}

TEST(ErectCommand, ErectsASyntheticTowerInThePinnedShape) {
  testing::TempDir dir;
  const auto out = dir / "tower";
  const testing::CommandRun synth = runTowerscan(
      "synth-tower " + out.string() + " --segments 3 --points 600000 --seed 2 --threads 2");
  ASSERT_EQ(synth.exit_code, 0) << synth.out;
  const auto truth = nlohmann::json::parse(testing::readFile(out / "truth.json"));
  ASSERT_EQ(truth.at("segments").size(), 3U);
  ASSERT_EQ(truth.at("joints").size(), 2U);
  ASSERT_TRUE(truth.at("joints")[0].at("lean_mrad").is_number());
  ASSERT_EQ(truth.at("top_axis_offset_mm").size(), 2U);

  const testing::CommandRun run = runTowerscan(erectArgs(out, truth));
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.out;
  const auto doc = nlohmann::json::parse(run.out.substr(run.out.find('{')));
  for (const char* key : {"tower", "segments", "joints", "top", "tolerances", "pass", "corrections",
                          "after_corrections", "warnings"})
    EXPECT_TRUE(doc.contains(key)) << key;
  ASSERT_EQ(doc.at("joints").size(), 2U);
  const auto& j = doc.at("joints")[0];
  for (const char* key : {"lower_segment", "upper_segment", "lean_mrad", "twist_deg",
                          "axis_offset_mm", "corner_steps_mm", "contact_ratio", "pass"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.at("corner_steps_mm").size(), 4U);
  EXPECT_EQ(doc.at("pass").get<bool>(), run.exit_code == 0);
  const auto& top = doc.at("top");
  ASSERT_FALSE(top.is_null());
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(top.at("axis_offset_mm")[a].get<double>(),
                truth.at("top_axis_offset_mm")[a].get<double>(), 3.0);
  }
  EXPECT_NEAR(top.at("height_mm").get<double>(), truth.at("top_height_mm").get<double>(), 5.0);
  EXPECT_EQ(doc.at("tolerances").at("verticality"), "H/4000");

  // The middle scan replaced by a file that is no scan: the chain breaks there.
  std::filesystem::copy_file(out / "truth.json", out / "broken.ply");
  std::string args = erectArgs(out, truth);
  const std::string middle = (out / truth.at("segments")[1].get<std::string>()).string();
  args.replace(args.find(middle), middle.size(), (out / "broken.ply").string());
  const testing::CommandRun broken = runTowerscan(args);
  ASSERT_EQ(broken.exit_code, 3) << broken.out;
  const auto bdoc = nlohmann::json::parse(broken.out.substr(broken.out.find('{')));
  EXPECT_FALSE(bdoc.at("segments")[1].at("analysed").get<bool>());
  EXPECT_TRUE(bdoc.at("top").is_null());
  EXPECT_TRUE(bdoc.at("joints")[1].at("axis_offset_mm").is_null());
  EXPECT_FALSE(bdoc.at("joints")[0].at("broken").is_null());
}

TEST(ErectCommand, RefusesOneScanAndAMismatchedDesignX) {
  testing::TempDir dir;
  const auto out = dir / "tower";
  ASSERT_EQ(runTowerscan("synth-tower " + out.string() + " --segments 2 --points 5000 --threads 1")
                .exit_code,
            0);
  const std::string a = (out / "segment_01.ply").string();
  const std::string b = (out / "segment_02.ply").string();
  EXPECT_EQ(runTowerscan("erect " + a).exit_code, 2);
  const testing::CommandRun mismatch = runTowerscan("erect " + a + " " + b + " --design-x 1,0,0");
  EXPECT_EQ(mismatch.exit_code, 2);
  EXPECT_NE(mismatch.out.find("once per scan"), std::string::npos) << mismatch.out;
}

}  // namespace
}  // namespace towerscan::server
