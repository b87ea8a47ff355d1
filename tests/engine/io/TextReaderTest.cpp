#include "engine/io/TextReader.h"

#include "engine/io/XyzWriter.h"
#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;

void expectPoints(const Cloud& cloud, const std::vector<Eigen::Vector3d>& expected,
                  double tolerance = 1e-4) {
  ASSERT_EQ(cloud.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LT((cloud.world(i) - expected[i]).norm(), tolerance) << "point " << i;
  }
}

TEST(TextReader, XyzWithExtraColumnsAndMixedBlanks) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.xyz", "1 2 3 255 0 0\n\t4.5\t-6e2  +7 0.25\r\n\n# a comment\n8 9 10");
  const ScanData data = readText(dir / "a.xyz");
  expectPoints(data.cloud, {{1, 2, 3}, {4.5, -600, 7}, {8, 9, 10}});
  EXPECT_EQ(data.header_points, 3U);
  EXPECT_EQ(data.format, ScanFormat::Xyz);
}

TEST(TextReader, CsvWithHeaderLine) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.csv", "X,Y,Z,Intensity\n1.5,2.5,3.5,10\n-1,-2,-3,11\n");
  const ScanData data = readText(dir / "a.csv", {}, ScanFormat::Csv);
  expectPoints(data.cloud, {{1.5, 2.5, 3.5}, {-1, -2, -3}});
  EXPECT_EQ(data.format, ScanFormat::Csv);
}

TEST(TextReader, PtsCountLineInMetres) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.pts", "2\n1.0 2.0 3.0 -1200 10 20 30\n0.001 0 0 5 1 2 3\n");
  const ScanData data = readText(dir / "a.pts", {.units = Units::Metres}, ScanFormat::Pts);
  expectPoints(data.cloud, {{1000, 2000, 3000}, {1, 0, 0}});
  EXPECT_EQ(data.header_points, 2U);
}

TEST(TextReader, NanAndInfAreDroppedAndCounted) {
  testing::TempDir dir;
  testing::writeFile(dir / "n.xyz", "nan 0 0\n1 2 3\n0 inf 0\n1e999 0 0\n");
  const ScanData data = readText(dir / "n.xyz");
  expectPoints(data.cloud, {{1, 2, 3}});
  EXPECT_EQ(data.dropped_nonfinite, 3U);
  ASSERT_EQ(data.warnings.size(), 1U);
  EXPECT_THAT(data.warnings[0], HasSubstr("dropped 3 of 4"));
}

TEST(TextReader, FarCoordinatesKeepPrecision) {
  testing::TempDir dir;
  testing::writeFile(dir / "far.xyz",
                     "4512345.678 6789012.345 123456.789\n4512355.679 6789002.346 123457.001\n");
  expectPoints(readText(dir / "far.xyz").cloud,
               {{4512345.678, 6789012.345, 123456.789}, {4512355.679, 6789002.346, 123457.001}},
               1e-3);
}

TEST(TextReader, RoundTripThroughTheWriter) {
  Cloud cloud;
  cloud.origin_mm = {2'000'000.0, -3'000'000.0, 10'000.0};
  cloud.points = {{1.25F, -2.5F, 3.0F}, {12000.0F, 8000.0F, -6000.0F}};
  testing::TempDir dir;
  for (const Units units : {Units::Millimetres, Units::Metres}) {
    writeXyz(dir / "rt.xyz", cloud, {.units = units, .decimals = units == Units::Metres ? 6 : 3});
    const ScanData data = readText(dir / "rt.xyz", {.units = units});
    expectPoints(data.cloud, {cloud.world(0), cloud.world(1)}, 2e-3);
  }
  writeXyz(dir / "rt.csv", cloud, {.separator = ',', .header = true});
  expectPoints(readText(dir / "rt.csv", {}, ScanFormat::Csv).cloud,
               {cloud.world(0), cloud.world(1)}, 2e-3);
}

class TextMalformed : public ::testing::Test {
 protected:
  std::string errorFor(const std::string& text, ScanFormat as = ScanFormat::Xyz) {
    testing::writeFile(dir_ / "bad.txt", text);
    const Error e = errorFrom([&] { (void)readText(dir_ / "bad.txt", {}, as); });
    EXPECT_EQ(e.stage(), "io." + std::string(formatName(as)));
    EXPECT_THAT(e.what(),
                HasSubstr("bad.txt (" + std::string(as == ScanFormat::Pts ? "PTS" : "XYZ") + ")"));
    return e.what();
  }
  testing::TempDir dir_;
};

TEST_F(TextMalformed, NonNumericLine) {
  EXPECT_THAT(errorFor("1 2 3\n4 5 6\n7 x 9\n"), HasSubstr("line 3: expected at least 3 numbers"));
}

TEST_F(TextMalformed, TooFewColumns) {
  EXPECT_THAT(errorFor("1 2 3\n4 5\n"), HasSubstr("line 2"));
}

TEST_F(TextMalformed, PtsCountDisagrees) {
  EXPECT_THAT(errorFor("3\n1.0 2.0 3.0\n4.0 5.0 6.0\n", ScanFormat::Pts),
              HasSubstr("declares 3 points but the file holds 2"));
}

TEST_F(TextMalformed, PtsCountLargerThanTheFileCouldHold) {
  EXPECT_THAT(errorFor("99999999999\n1 2 3\n", ScanFormat::Pts),
              HasSubstr("more than the file could hold"));
}

TEST_F(TextMalformed, HeaderOnly) {
  EXPECT_THAT(errorFor("x y z\n"), HasSubstr("no points"));
}

TEST_F(TextMalformed, AllNan) {
  EXPECT_THAT(errorFor("nan nan nan\n"), HasSubstr("all 1 points have NaN or Inf"));
}

}  // namespace
}  // namespace towerscan::engine
