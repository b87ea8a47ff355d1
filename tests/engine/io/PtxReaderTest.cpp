#include "engine/io/PtxReader.h"

#include "engine/io/PtxWriter.h"
#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;

// Station 1: identity. Station 2: 90° about z, then translated by (10, 20, 1) m, written
// row-vector style: row i is where axis i goes, the last row is the translation.
const std::string kTwoStations =
    "2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
    "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
    "1.000 2.000 3.000 0.5\n0 0 0 0\n4.5 -1.25 0.5 0.2 10 20 30\n-1 -1 -1 0.3\n"
    "1\n3\n10 20 1\n0 1 0\n-1 0 0\n0 0 1\n"
    "0 1 0 0\n-1 0 0 0\n0 0 1 0\n10 20 1 1\n"
    "1 0 0 0.5\n0 2 0 0.5\n0 0 0 0\n";

TEST(PtxReader, TwoStationsLandInTheCommonFrame) {
  testing::TempDir dir;
  testing::writeFile(dir / "two.ptx", kTwoStations);
  const ScanData data = readPtx(dir / "two.ptx", {.units = Units::Metres});
  EXPECT_EQ(data.stations, 2U);
  EXPECT_EQ(data.header_points, 7U);
  const std::vector<Eigen::Vector3d> expected_m = {
      {1, 2, 3}, {4.5, -1.25, 0.5}, {-1, -1, -1}, {10, 21, 1}, {8, 20, 1}};
  ASSERT_EQ(data.cloud.size(), expected_m.size());
  for (std::size_t i = 0; i < expected_m.size(); ++i) {
    EXPECT_LT((data.cloud.world(i) - expected_m[i] * 1000.0).norm(), 1e-3) << "point " << i;
  }
  EXPECT_EQ(data.cloud.station, (std::vector<std::uint16_t>{0, 0, 0, 1, 1}));
}

// A station's points are in its scanner's frame, so the scanner stands at its 4x4's
// translation, scaled by the units like the points.
TEST(PtxReader, StationOriginsAreTheTransformTranslationsInMillimetres) {
  testing::TempDir dir;
  testing::writeFile(dir / "two.ptx", kTwoStations);
  const ScanData metres = readPtx(dir / "two.ptx", {.units = Units::Metres});
  ASSERT_EQ(metres.station_origins_mm.size(), 2U);
  EXPECT_EQ(metres.station_origins_mm[0], Eigen::Vector3d::Zero());
  EXPECT_LT((metres.station_origins_mm[1] - Eigen::Vector3d(10000.0, 20000.0, 1000.0)).norm(),
            1e-9);
  const ScanData mm = readPtx(dir / "two.ptx", {.units = Units::Millimetres});
  ASSERT_EQ(mm.station_origins_mm.size(), 2U);
  EXPECT_LT((mm.station_origins_mm[1] - Eigen::Vector3d(10.0, 20.0, 1.0)).norm(), 1e-12);
  EXPECT_EQ(mm.units, Units::Millimetres);
}

// PTX is metres by its format: without units asked for, the numbers are read as metres.
TEST(PtxReader, MetresUnlessToldOtherwise) {
  testing::TempDir dir;
  testing::writeFile(dir / "two.ptx", kTwoStations);
  for (const ScanData& data : {readPtx(dir / "two.ptx"), readScan(dir / "two.ptx")}) {
    EXPECT_EQ(data.units, Units::Metres);
    ASSERT_EQ(data.station_origins_mm.size(), 2U);
    EXPECT_LT((data.station_origins_mm[1] - Eigen::Vector3d(10000.0, 20000.0, 1000.0)).norm(),
              1e-9);
    EXPECT_LT((data.cloud.world(0) - Eigen::Vector3d(1000.0, 2000.0, 3000.0)).norm(), 1e-3);
  }
  const ScanData asked = readScan(dir / "two.ptx", {.units = Units::Millimetres});
  EXPECT_EQ(asked.units, Units::Millimetres);
  EXPECT_LT((asked.cloud.world(0) - Eigen::Vector3d(1.0, 2.0, 3.0)).norm(), 1e-4);
}

TEST(PtxReader, OneStationHasNoStationIndex) {
  testing::TempDir dir;
  testing::writeFile(dir / "one.ptx", kTwoStations.substr(0, kTwoStations.find("1\n3\n")));
  const ScanData data = readPtx(dir / "one.ptx");
  EXPECT_EQ(data.stations, 1U);
  EXPECT_EQ(data.cloud.size(), 3U);
  EXPECT_TRUE(data.cloud.station.empty());
  EXPECT_NEAR(data.cloud.world(0).z(), 3000.0, 1e-3);  // metres by default, as PTX is
}

TEST(PtxReader, RoundTripThroughTheWriter) {
  PtxStation a;
  a.cloud.origin_mm = {1000, 0, 0};
  a.cloud.points = {{1.5F, 2.5F, -3.25F}, {-4000.0F, 250.0F, 12.0F}};
  a.columns = 1;
  a.rows = 3;  // one cell without return
  PtxStation b;
  b.cloud.points = {{100.0F, 200.0F, 300.0F}};
  // Site coordinates far from the scan origin; the stations 30-70 m apart.
  a.station_to_common = Eigen::Translation3d(5'000'000.0, 7'000'000.0, 50'000.0);
  b.station_to_common = Eigen::Translation3d(5'030'000.0, 7'070'000.0, 55'000.0) *
                        Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.1, 1.0).normalized());
  testing::TempDir dir;
  writePtx(dir / "rt.ptx", {a, b}, Units::Metres);
  const ScanData data = readPtx(dir / "rt.ptx", {.units = Units::Metres});
  EXPECT_EQ(data.stations, 2U);
  EXPECT_EQ(data.header_points, 4U);
  ASSERT_EQ(data.cloud.size(), 3U);
  // Micrometres in the file; float steps below 0.01 mm within 100 m of the cloud origin.
  EXPECT_LT((data.cloud.world(0) - a.station_to_common * a.cloud.world(0)).norm(), 0.01);
  EXPECT_LT((data.cloud.world(1) - a.station_to_common * a.cloud.world(1)).norm(), 0.01);
  EXPECT_LT((data.cloud.world(2) - b.station_to_common * b.cloud.world(0)).norm(), 0.01);
  EXPECT_EQ(data.cloud.station, (std::vector<std::uint16_t>{0, 0, 1}));
}

class PtxMalformed : public ::testing::Test {
 protected:
  std::string errorFor(const std::string& text) {
    testing::writeFile(dir_ / "bad.ptx", text);
    const Error e = errorFrom([&] { (void)readPtx(dir_ / "bad.ptx"); });
    EXPECT_EQ(e.stage(), "io.ptx");
    EXPECT_THAT(e.what(), HasSubstr("bad.ptx (PTX)"));
    return e.what();
  }
  testing::TempDir dir_;
};

TEST_F(PtxMalformed, TruncatedPoints) {
  EXPECT_THAT(errorFor(kTwoStations.substr(0, kTwoStations.size() - 8)),
              HasSubstr("station 2, line 27: truncated data: 2 of 3 points"));
}

TEST_F(PtxMalformed, ColumnConventionTransformIsRefused) {
  std::string text = kTwoStations;
  text.replace(text.find("10 20 1 1\n"), 10, "0 0 0 1\n");
  text.replace(text.find("0 1 0 0\n-1 0 0 0"), 8, "0 1 0 10\n");
  EXPECT_THAT(errorFor(text), HasSubstr("last column is not 0 0 0 1"));
}

TEST_F(PtxMalformed, GridLargerThanTheFileCouldHold) {
  EXPECT_THAT(errorFor("100000\n100000\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                       "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 2 3\n"),
              HasSubstr("more than the file could hold"));
}

TEST_F(PtxMalformed, NonNumericPoint) {
  std::string text = kTwoStations;
  text.replace(text.find("4.5 -1.25"), 3, "abc");
  EXPECT_THAT(errorFor(text), HasSubstr("line 13: expected a point"));
}

TEST_F(PtxMalformed, OnlyNoReturns) {
  EXPECT_THAT(errorFor("1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                       "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n0 0 0 0\n"),
              HasSubstr("no return"));
}

TEST_F(PtxMalformed, BadHeader) {
  EXPECT_THAT(errorFor("2\n2\n0 0\n"), HasSubstr("scanner position"));
}

}  // namespace
}  // namespace towerscan::engine
