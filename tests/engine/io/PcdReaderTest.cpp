#include "engine/io/PcdReader.h"

#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;
using testing::put;

std::string header(const std::string& fields, const std::string& sizes, const std::string& types,
                   int width, int height, const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " +
         sizes + "\nTYPE " + types + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " +
         std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(width * height) + "\nDATA " + data + "\n";
}

TEST(PcdReader, AsciiOrganisedDropsNanPoints) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.pcd",
                     header("label x y z", "4 4 4 4", "U F F F", 2, 2, "ascii") +
                         "1 0.5 1.5 2.5\n0 nan nan nan\n20 -1 -2 -3\n0 nan nan nan\n");
  const ScanData data = readPcd(dir / "a.pcd", {.units = Units::Metres});
  EXPECT_EQ(data.header_points, 4U);
  EXPECT_EQ(data.dropped_nonfinite, 2U);
  ASSERT_EQ(data.cloud.size(), 2U);
  EXPECT_LT((data.cloud.world(0) - Eigen::Vector3d(500, 1500, 2500)).norm(), 1e-3);
  EXPECT_LT((data.cloud.world(1) - Eigen::Vector3d(-1000, -2000, -3000)).norm(), 1e-3);
  ASSERT_EQ(data.warnings.size(), 1U);
  EXPECT_THAT(data.warnings[0], HasSubstr("dropped 2 of 4"));
}

std::string binaryPcd(int points) {
  std::string bytes = header("x y z rgb", "4 8 4 4", "F F F U", points, 1, "binary");
  for (int i = 0; i < points; ++i) {
    put(bytes, static_cast<float>(i));
    put(bytes, 1e6 + i);  // double y
    put(bytes, -static_cast<float>(i));
    put(bytes, std::uint32_t{0xFF00FF});
  }
  return bytes;
}

TEST(PcdReader, BinaryWithDoubleField) {
  testing::TempDir dir;
  testing::writeFile(dir / "b.pcd", binaryPcd(3));
  const ScanData data = readPcd(dir / "b.pcd");
  ASSERT_EQ(data.cloud.size(), 3U);
  EXPECT_LT((data.cloud.world(2) - Eigen::Vector3d(2, 1e6 + 2, -2)).norm(), 1e-4);
  EXPECT_TRUE(data.warnings.empty());
}

class PcdMalformed : public ::testing::Test {
 protected:
  std::string errorFor(const std::string& bytes) {
    testing::writeFile(dir_ / "bad.pcd", bytes);
    const Error e = errorFrom([&] { (void)readPcd(dir_ / "bad.pcd"); });
    EXPECT_EQ(e.stage(), "io.pcd");
    EXPECT_THAT(e.what(), HasSubstr("bad.pcd (PCD)"));
    return e.what();
  }
  testing::TempDir dir_;
};

// The 460-byte file that made the analysis take 7.8 GB: a compressed block claiming
// 500 points of a million doubles each (4,000,006,000 bytes).
std::string hugePointPcd() {
  std::string bytes = header("x y z big", "4 4 4 8", "F F F F", 500, 1, "binary_compressed");
  bytes.replace(bytes.find("TYPE"), 0, "COUNT 1 1 1 1000000\n");
  put(bytes, std::uint32_t{16});
  put(bytes, std::uint32_t{500u * (12u + 8'000'000u)});
  bytes += std::string(16, '\0');
  return bytes;
}

TEST_F(PcdMalformed, APointOfMegabytesIsRefused) {
  EXPECT_THAT(errorFor(hugePointPcd()), HasSubstr("a point of 8000012 bytes"));
}

TEST_F(PcdMalformed, ACompressedBlockClaimingMoreThanLzfCanUnpackIsRefused) {
  // 10 million points of 12 bytes from a 16-byte block: 7.5 million times its size.
  std::string bytes = header("x y z", "4 4 4", "F F F", 10'000'000, 1, "binary_compressed");
  put(bytes, std::uint32_t{16});
  put(bytes, std::uint32_t{120'000'000});
  bytes += std::string(16, '\0');
  EXPECT_THAT(errorFor(bytes), HasSubstr("more than LZF's 88-fold maximum"));
}

TEST_F(PcdMalformed, AsciiValuesCountEveryCountOfAField) {
  // A field of 1000 values per point: 3 points need 6000 bytes, not the 24 that 4 fields
  // of one value would.
  std::string bytes = header("x y z w", "4 4 4 4", "F F F F", 3, 1, "ascii");
  bytes.replace(bytes.find("TYPE"), 0, "COUNT 1 1 1 1000\n");
  for (int i = 0; i < 4; ++i) bytes += "1 2 3 4\n";
  EXPECT_THAT(errorFor(bytes), HasSubstr("truncated"));
}

TEST_F(PcdMalformed, TruncatedBinary) {
  std::string bytes = binaryPcd(3);
  bytes.resize(bytes.size() - 4);
  EXPECT_THAT(errorFor(bytes), HasSubstr("truncated"));
}

TEST_F(PcdMalformed, CountLargerThanTheFileCouldHold) {
  std::string bytes = binaryPcd(1);
  bytes.replace(bytes.find("WIDTH 1"), 7, "WIDTH 4000000000");
  bytes.replace(bytes.find("POINTS 1"), 8, "POINTS 4000000000");
  EXPECT_THAT(errorFor(bytes), HasSubstr("4000000000 points"));
}

TEST_F(PcdMalformed, PointsDisagreeWithWidthTimesHeight) {
  std::string bytes = binaryPcd(2);
  bytes.replace(bytes.find("POINTS 2"), 8, "POINTS 3");
  EXPECT_THAT(errorFor(bytes), HasSubstr("WIDTH x HEIGHT"));
}

TEST_F(PcdMalformed, ZeroPoints) {
  EXPECT_THAT(errorFor(header("x y z", "4 4 4", "F F F", 0, 1, "binary")), HasSubstr("0 points"));
}

TEST_F(PcdMalformed, NoXyzFields) {
  EXPECT_THAT(errorFor(header("a b c", "4 4 4", "F F F", 1, 1, "ascii") + "1 2 3\n"),
              HasSubstr("no x, y and z"));
}

TEST_F(PcdMalformed, UnknownEncoding) {
  EXPECT_THAT(errorFor(header("x y z", "4 4 4", "F F F", 1, 1, "zip") + "1 2 3\n"),
              HasSubstr("unknown DATA encoding"));
}

TEST_F(PcdMalformed, NonNumericAscii) {
  EXPECT_THAT(errorFor(header("x y z", "4 4 4", "F F F", 2, 1, "ascii") + "1 2 3\na b c\n"),
              HasSubstr("line 12: expected 3 numbers"));
}

TEST_F(PcdMalformed, TruncatedAscii) {
  EXPECT_THAT(
      errorFor(header("x y z", "4 4 4", "F F F", 3, 1, "ascii") + "1.0 2.0 3.0\n4.0 5.0 6.0\n"),
      HasSubstr("truncated data: 2 of 3"));
}

}  // namespace
}  // namespace towerscan::engine
