#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-stations-token";

// The stations of the synth scan whose upper face matters, as 4 PTX files in metres.
const TempDir& stations() {
  static const TempDir dir;
  static const bool made = [] {
    const CommandRun synth = runTowerscan("synth " + dir.path().string() +
                                          " --points 200000 --seed 1 --threads 2 --stations-ptx");
    EXPECT_EQ(synth.exit_code, 0) << synth.out;
    return true;
  }();
  (void)made;
  return dir;
}

httplib::MultipartFormDataItems stationParts(int count) {
  httplib::MultipartFormDataItems items;
  for (int s = 1; s <= count; ++s) {
    std::string name = "upper_s";
    name += std::to_string(s);
    name += ".ptx";
    items.push_back({"file", readFile(stations() / name), name, "application/octet-stream"});
  }
  return items;
}

struct StationsUpload : BackendTest {};

TEST_P(StationsUpload, SeveralFilePartsAreOneScanWithAStationsSection) {
  ServerProcess server(dir / "var", kToken, {"--workers", "1", "--threads-per-job", "2"});
  auto client = server.client();
  httplib::MultipartFormDataItems items = stationParts(4);
  // An identity transform for station 2, to see it stored and reported.
  items.push_back({"transform_2", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "", "text/plain"});
  auto up = client.Post("/api/v1/scans?tower=T1&segment=S13&order=13&units=m", items);
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 202) << up->body;
  const json accepted = json::parse(up->body);
  const json job = waitForJob(client, accepted["job_id"].get<std::int64_t>());
  ASSERT_EQ(job["state"], "succeeded") << job.dump();
  auto res =
      client.Get("/api/v1/scans/" + std::to_string(accepted["scan_id"].get<int>()) + "/analysis");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json analysis = json::parse(res->body);
  ASSERT_TRUE(analysis.contains("stations")) << res->body.substr(0, 400);
  const json& st = analysis["stations"];
  ASSERT_EQ(st.size(), 4U);
  EXPECT_EQ(st[0]["file"], "upper_s1.ptx");
  EXPECT_EQ(st[3]["file"], "upper_s4.ptx");
  std::size_t points = 0;
  for (const auto& s : st) points += s["points"].get<std::size_t>();
  EXPECT_EQ(points, analysis["input_points"].get<std::size_t>());
  EXPECT_EQ(analysis["read"]["stations"], 4);
  EXPECT_FALSE(analysis["upper"].is_null());
  // Stored by id, never by the client's names.
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir / "var")) {
    EXPECT_EQ(entry.path().filename().string().find("upper_s"), std::string::npos) << entry.path();
  }
}

TEST_P(StationsUpload, ANonRigidTransformOrAStrayTransformIsRefused) {
  ServerProcess server(dir / "var", kToken, {"--workers", "1"});
  auto client = server.client();
  httplib::MultipartFormDataItems scaled = stationParts(2);
  scaled.push_back({"transform_2", "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "", "text/plain"});
  auto res = client.Post("/api/v1/scans?tower=T1&segment=S13&units=m", scaled);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 422) << res->body;
  EXPECT_NE(res->body.find("not rigid"), std::string::npos) << res->body;

  httplib::MultipartFormDataItems stray = stationParts(2);
  stray.push_back({"transform_5", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "", "text/plain"});
  res = client.Post("/api/v1/scans?tower=T1&segment=S13&units=m", stray);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400) << res->body;
  EXPECT_NE(res->body.find("transform_5"), std::string::npos) << res->body;

  res = client.Post("/api/v1/scans?tower=T1&segment=S13&units=m&register=maybe", stationParts(2));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400) << res->body;
}

INSTANTIATE_TEST_SUITE_P(Backends, StationsUpload, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
