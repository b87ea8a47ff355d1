#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

namespace towerscan::server {
namespace {

using nlohmann::json;
using testing::runTowerscan;
using testing::TempDir;

// The synth pair with every station as its own PTX in metres and the two manifests.
const TempDir& stationPair() {
  static const TempDir dir;
  static const bool written = [] {
    const auto run = runTowerscan("synth " + dir.path().string() +
                                  " --points 300000 --seed 1 --threads 2 --stations-ptx");
    EXPECT_EQ(run.exit_code, 0) << run.out;
    return true;
  }();
  (void)written;
  return dir;
}

std::string at(const std::string& name) {
  return (stationPair() / name).string();
}

json checkJson(const std::string& args) {
  const auto run = runTowerscan("check --threads 2 --json " + args);
  EXPECT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.out;
  return json::parse(run.out);
}

void expectSameCorners(const json& a, const json& b) {
  for (std::size_t i = 0; i < 4; ++i) {
    for (const char* key : {"dx_mm", "dy_mm", "dz_mm"}) {
      EXPECT_NEAR(a["pairs"][i][key].get<double>(), b["pairs"][i][key].get<double>(), 0.5)
          << a["pairs"][i]["corner"] << " " << key;
    }
  }
}

TEST(StationsCommand, SynthWritesEachStationAsItsOwnPtxWithAManifest) {
  const json manifest = json::parse(testing::readFile(stationPair() / "upper_stations.json"));
  EXPECT_EQ(manifest["units"], "m");
  ASSERT_EQ(manifest["stations"].size(), 4U);
  EXPECT_EQ(manifest["stations"][0]["file"], "upper_s1.ptx");
}

TEST(StationsCommand, ManifestsAndStationListsGiveTheMergedPlyCorners) {
  const json merged = checkJson(at("upper.ply") + " " + at("lower.ply"));
  const json manifests = checkJson(at("upper_stations.json") + " " + at("lower_stations.json"));
  expectSameCorners(manifests, merged);
  ASSERT_EQ(manifests["upper"]["stations"].size(), 4U);
  EXPECT_GT(manifests["upper"]["stations"][2]["points"].get<int>(), 1000);
  EXPECT_TRUE(manifests["upper"]["stations"][0]["icp"].is_null());

  std::string lists = "--units m";
  for (const std::string scan : {"upper", "lower"}) {
    for (char s = '1'; s <= '4'; ++s) {
      std::string name = scan;
      name += "_s";
      name += s;
      name += ".ptx";
      lists += ' ';
      lists += at(name);
    }
    if (scan == "upper") lists += " --";
  }
  expectSameCorners(checkJson(lists), merged);
  EXPECT_FALSE(merged["upper"].contains("stations"));
}

TEST(StationsCommand, IcpOnConsistentStationsKeepsTheCorners) {
  const auto analyze = [](const std::string& args) {
    const auto run = runTowerscan("analyze --threads 2 --json " + args);
    EXPECT_EQ(run.exit_code, 0) << run.out;
    return json::parse(run.out);
  };
  const json merged = analyze(at("upper.ply"));
  const json refined = analyze("--register icp " + at("upper_stations.json"));
  for (const auto& [corner, position] : merged["upper"]["corners"].items()) {
    for (std::size_t axis = 0; axis < 3; ++axis) {
      EXPECT_NEAR(refined["upper"]["corners"][corner][axis].get<double>(),
                  position[axis].get<double>(), 0.5)
          << corner << " axis " << axis;
    }
  }
  const json& st = refined["stations"];
  ASSERT_EQ(st.size(), 4U);
  EXPECT_TRUE(st[0]["icp"]["anchor"].get<bool>());
  for (std::size_t s = 1; s < 4; ++s) {
    EXPECT_TRUE(st[s]["icp"]["applied"].get<bool>()) << st[s].dump();
    EXPECT_LT(st[s]["icp"]["correction_mm"].get<double>(), 0.5);
    EXPECT_GT(st[s]["icp"]["fitness"].get<double>(), 0.1);
  }
}

TEST(StationsCommand, BadStationInputIsAClearError) {
  const TempDir dir;
  const auto write = [&](const std::string& name, const json& doc) {
    testing::writeFile(dir / name, doc.dump());
    return (dir / name).string();
  };
  const std::string ptx = at("upper_s1.ptx");
  const auto failure = [](const std::string& args, int status = 1) {
    const auto run = runTowerscan("analyze " + args, "&1");
    EXPECT_EQ(run.exit_code, status) << run.out;
    return run.out;
  };
  // A missing file is status 2 in every command, named on the command line or in a manifest.
  EXPECT_NE(failure(write("missing.json", {{"stations", {{{"file", "nowhere.ptx"}}}}}), 2)
                .find("nowhere.ptx does not exist"),
            std::string::npos);
  EXPECT_NE(failure(write("mixed.json",
                          {{"units", "m"}, {"stations", {{{"file", ptx}, {"units", "mm"}}}}}))
                .find("mixed units"),
            std::string::npos);
  const json scaled = {{2, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  EXPECT_NE(failure(write("scaled.json",
                          {{"units", "m"}, {"stations", {{{"file", ptx}, {"transform", scaled}}}}}))
                .find("not rigid"),
            std::string::npos);
  EXPECT_NE(failure(write("empty.json", {{"stations", json::array()}})).find("non-empty"),
            std::string::npos);
  const auto three = runTowerscan("check " + ptx + " " + ptx + " " + ptx, "&1");
  EXPECT_EQ(three.exit_code, 2) << three.out;
  EXPECT_NE(three.out.find("--"), std::string::npos);
}

}  // namespace
}  // namespace towerscan::server
