#include "engine/io/PlyReader.h"

#include "engine/io/ScanReader.h"
#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;
using testing::put;

const std::vector<Eigen::Vector3d> kPoints = {
    {1.5, -2.25, 3.0}, {1000.125, 2000.5, -3000.75}, {-0.5, 0.0, 42.0}};

void expectPoints(const Cloud& cloud, const std::vector<Eigen::Vector3d>& expected,
                  double tolerance = 1e-4) {
  ASSERT_EQ(cloud.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LT((cloud.world(i) - expected[i]).norm(), tolerance) << "point " << i;
  }
}

TEST(PlyReader, AsciiSkipsOtherPropertiesAndElements) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.ply",
                     "ply\nformat ascii 1.0\ncomment hand-made\n"
                     "element camera 1\nproperty float view_x\n"
                     "element vertex 3\nproperty uchar red\nproperty float x\nproperty float y\n"
                     "property list uchar int extra\nproperty double z\n"
                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                     "7.5\n"
                     "255 1.5 -2.25 2 9 9 3.0\n"
                     "0 1000.125 2000.5 0 -3000.75\n"
                     "12 -0.5 0 1 4 42\n"
                     "3 0 1 2\n");
  const ScanData data = readPly(dir / "a.ply");
  expectPoints(data.cloud, kPoints);
  EXPECT_EQ(data.header_points, 3U);
  EXPECT_EQ(data.format, ScanFormat::Ply);
  EXPECT_TRUE(data.warnings.empty());
  EXPECT_TRUE(data.cloud.station.empty());
}

std::string binaryPly(bool big, bool doubles, const std::vector<Eigen::Vector3d>& points) {
  std::string bytes = std::string("ply\nformat ") +
                      (big ? "binary_big_endian" : "binary_little_endian") + " 1.0\n" +
                      "element vertex " + std::to_string(points.size()) + "\n" +
                      "property float intensity\n";
  const char* type = doubles ? "double" : "float";
  for (const char* axis : {"x", "y", "z"}) {
    bytes += std::string("property ") + type + " " + axis + "\n";
  }
  bytes += "property uchar flags\nelement face 1\nproperty list uchar int vertex_indices\n";
  bytes += "end_header\n";
  for (const auto& p : points) {
    put(bytes, 0.5F, big);
    for (int axis = 0; axis < 3; ++axis) {
      if (doubles) {
        put(bytes, p[axis], big);
      } else {
        put(bytes, static_cast<float>(p[axis]), big);
      }
    }
    put(bytes, std::uint8_t{7}, big);
  }
  put(bytes, std::uint8_t{3}, big);
  for (int i = 0; i < 3; ++i) put(bytes, i, big);
  return bytes;
}

TEST(PlyReader, BinaryLittleEndianFloat) {
  testing::TempDir dir;
  testing::writeFile(dir / "le.ply", binaryPly(false, false, kPoints));
  const ScanData data = readPly(dir / "le.ply");
  expectPoints(data.cloud, kPoints);
  EXPECT_TRUE(data.warnings.empty());
}

TEST(PlyReader, BinaryBigEndianDouble) {
  testing::TempDir dir;
  testing::writeFile(dir / "be.ply", binaryPly(true, true, kPoints));
  expectPoints(readPly(dir / "be.ply").cloud, kPoints, 1e-9);
}

TEST(PlyReader, BinaryBigEndianFloat) {
  testing::TempDir dir;
  testing::writeFile(dir / "bef.ply", binaryPly(true, false, kPoints));
  expectPoints(readPly(dir / "bef.ply").cloud, kPoints);
}

TEST(PlyReader, FarFromOriginKeepsPrecision) {
  // Site coordinates 1e6-1e7 mm: doubles in the file must survive the float cloud.
  const std::vector<Eigen::Vector3d> far = {{4'512'345.678, 6'789'012.345, 123'456.789},
                                            {4'512'345.679, 6'789'012.346, 123'456.790},
                                            {4'500'000.001, 6'800'000.002, 130'000.003}};
  testing::TempDir dir;
  testing::writeFile(dir / "far.ply", binaryPly(false, true, far));
  const ScanData data = readPly(dir / "far.ply");
  expectPoints(data.cloud, far, 1e-3);
  EXPECT_LT((data.cloud.origin_mm - far[0]).norm(), 2e4);
}

TEST(PlyReader, BinaryVertexWithListIsParsedPerPoint) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
      "property list uchar float normals\nproperty float y\nproperty float z\nend_header\n";
  put(bytes, 1.0F);
  put(bytes, std::uint8_t{2});
  put(bytes, 9.0F);
  put(bytes, 9.0F);
  put(bytes, 2.0F);
  put(bytes, 3.0F);
  put(bytes, 4.0F);
  put(bytes, std::uint8_t{0});
  put(bytes, 5.0F);
  put(bytes, 6.0F);
  testing::TempDir dir;
  testing::writeFile(dir / "list.ply", bytes);
  expectPoints(readPly(dir / "list.ply").cloud, {{1, 2, 3}, {4, 5, 6}});
}

TEST(PlyReader, BinaryElementWithListBeforeVertexIsSkipped) {
  std::string bytes =
      "ply\nformat binary_big_endian 1.0\nelement meta 2\nproperty list uint short tags\n"
      "property double weight\nelement vertex 1\nproperty short x\nproperty int y\n"
      "property uchar z\nend_header\n";
  const bool big = true;
  put(bytes, std::uint32_t{3}, big);
  for (int tag : {1, 2, 3}) put(bytes, static_cast<std::int16_t>(tag), big);
  put(bytes, 0.5, big);
  put(bytes, std::uint32_t{0}, big);
  put(bytes, 1.5, big);
  put(bytes, std::int16_t{-7}, big);
  put(bytes, std::int32_t{100000}, big);
  put(bytes, std::uint8_t{200}, big);
  testing::TempDir dir;
  testing::writeFile(dir / "meta.ply", bytes);
  expectPoints(readPly(dir / "meta.ply").cloud, {{-7, 100000, 200}});
  bytes.resize(bytes.size() - 8);  // into the second meta record
  testing::writeFile(dir / "meta.ply", bytes);
  const Error e = errorFrom([&] { (void)readPly(dir / "meta.ply"); });
  EXPECT_THAT(e.what(), HasSubstr("truncated"));
}

TEST(PlyReader, UnitsInMetresBecomeMillimetres) {
  testing::TempDir dir;
  testing::writeFile(dir / "m.ply",
                     "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                     "property float y\nproperty float z\nend_header\n1.5 -2 0.25\n");
  const ScanData data = readPly(dir / "m.ply", {.units = Units::Metres});
  expectPoints(data.cloud, {{1500, -2000, 250}});
}

TEST(PlyReader, NonFinitePointsAreDroppedAndCounted) {
  testing::TempDir dir;
  std::vector<Eigen::Vector3d> points = kPoints;
  points.insert(points.begin(), {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0});
  points.push_back({0.0, std::numeric_limits<double>::infinity(), 0.0});
  testing::writeFile(dir / "nan.ply", binaryPly(false, false, points));
  const ScanData data = readPly(dir / "nan.ply");
  expectPoints(data.cloud, kPoints);
  EXPECT_EQ(data.dropped_nonfinite, 2U);
  EXPECT_EQ(data.header_points, 5U);
  ASSERT_EQ(data.warnings.size(), 1U);
  EXPECT_THAT(data.warnings[0], HasSubstr("2 of 5"));
}

TEST(PlyReader, OnlyNonFinitePointsIsAnError) {
  testing::TempDir dir;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  testing::writeFile(dir / "allnan.ply", binaryPly(false, false, {{nan, nan, nan}}));
  const Error e = errorFrom([&] { (void)readPly(dir / "allnan.ply"); });
  EXPECT_EQ(e.stage(), "io.ply");
  EXPECT_THAT(e.what(), HasSubstr("NaN or Inf"));
}

class PlyMalformed : public ::testing::Test {
 protected:
  std::string errorFor(const std::string& bytes) {
    testing::writeFile(dir_ / "bad.ply", bytes);
    const Error e = errorFrom([&] { (void)readPly(dir_ / "bad.ply"); });
    EXPECT_EQ(e.stage(), "io.ply");
    EXPECT_THAT(e.what(), HasSubstr("bad.ply (PLY)"));
    return e.what();
  }
  testing::TempDir dir_;
};

TEST_F(PlyMalformed, TruncatedBinaryData) {
  std::string bytes = binaryPly(false, false, kPoints);
  bytes.resize(bytes.size() - 20);  // into the last vertex
  EXPECT_THAT(errorFor(bytes), HasSubstr("truncated"));
}

TEST_F(PlyMalformed, CountLargerThanTheFileCouldHold) {
  std::string bytes = binaryPly(false, false, kPoints);
  bytes.replace(bytes.find("vertex 3"), 8, "vertex 999999999999999");
  EXPECT_THAT(errorFor(bytes), HasSubstr("999999999999999"));
}

TEST_F(PlyMalformed, TruncatedAscii) {
  EXPECT_THAT(
      errorFor("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
               "property float y\nproperty float z\nend_header\n10 20 30\n40 50 60\n70 80\n"),
      HasSubstr("fewer than 3 values"));
}

TEST_F(PlyMalformed, NonNumericAscii) {
  EXPECT_THAT(errorFor("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                       "property float y\nproperty float z\nend_header\n1 2 3\n4 five 6\n"),
              HasSubstr("line 9: non-numeric"));
}

TEST_F(PlyMalformed, ZeroVertices) {
  EXPECT_THAT(errorFor("ply\nformat binary_little_endian 1.0\nelement vertex 0\n"
                       "property float x\nproperty float y\nproperty float z\nend_header\n"),
              HasSubstr("0 vertices"));
}

TEST_F(PlyMalformed, MissingEndHeader) {
  EXPECT_THAT(errorFor("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
              HasSubstr("end_header"));
}

TEST_F(PlyMalformed, MissingCoordinate) {
  EXPECT_THAT(errorFor("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                       "property float y\nend_header\n1 2\n"),
              HasSubstr("no scalar property z"));
}

TEST_F(PlyMalformed, UnknownPropertyType) {
  EXPECT_THAT(errorFor("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n"),
              HasSubstr("unknown type"));
}

TEST(PlyReader, TrailingBytesAreAWarning) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (float v : {1.0F, 2.0F, 3.0F}) put(bytes, v);
  bytes += "junk";
  testing::TempDir dir;
  testing::writeFile(dir / "tail.ply", bytes);
  const ScanData data = readPly(dir / "tail.ply");
  EXPECT_EQ(data.cloud.size(), 1U);
  ASSERT_EQ(data.warnings.size(), 1U);
  EXPECT_THAT(data.warnings[0], HasSubstr("4 bytes"));
}

}  // namespace
}  // namespace towerscan::engine
