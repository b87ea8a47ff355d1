#include "service/StationsJson.h"

#include <gtest/gtest.h>

namespace towerscan::service {
namespace {

TEST(StationsJson, OriginIsTheScannerPositionOrNull) {
  engine::StationsScan scan;
  engine::StationReport ptx;
  ptx.label = "a.ptx";
  ptx.points = 10;
  ptx.transform.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  ptx.origin_mm = Eigen::Vector3d(5000.25, -12.5, 1500.0);
  engine::StationReport ply;
  ply.index = 1;
  ply.file = 1;
  ply.label = "b.ply";
  scan.stations = {ptx, ply};
  const nlohmann::json json = stationsJson(scan);
  ASSERT_EQ(json.size(), 2U);
  EXPECT_EQ(json[0]["file"], "a.ptx");
  EXPECT_EQ(json[0]["origin_mm"], nlohmann::json({5000.25, -12.5, 1500.0}));
  EXPECT_EQ(json[0]["transform"][1][3], 2.0);
  EXPECT_TRUE(json[0]["icp"].is_null());
  EXPECT_EQ(json[1]["file"], "b.ply");
  ASSERT_TRUE(json[1].contains("origin_mm"));
  EXPECT_TRUE(json[1]["origin_mm"].is_null());
}

}  // namespace
}  // namespace towerscan::service
