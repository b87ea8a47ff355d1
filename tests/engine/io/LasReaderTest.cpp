#include "engine/io/LasReader.h"

#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;
using testing::poke;
using testing::put;

constexpr std::array<std::uint16_t, 11> kRecordBytes = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

struct LasSpec {
  std::uint8_t minor = 2;
  std::uint8_t format = 0;
  std::vector<std::array<std::int32_t, 3>> raw = {{0, 0, 0}, {1000, -2000, 300}, {-5, 7, 123456}};
  Eigen::Vector3d scale{0.001, 0.01, 0.0001};
  Eigen::Vector3d offset{674'000.0, 1'206'000.0, 600.0};
  std::uint8_t format_flags = 0;
  std::int64_t declared = -1;  ///< point count in the header; -1 = raw.size()
};

/// A LAS file written field by field after LAS 1.4 R15 table 3 (1.2 and 1.3 share the start).
std::string makeLas(const LasSpec& spec) {
  const std::uint16_t header = spec.minor >= 4 ? 375 : spec.minor == 3 ? 235 : 227;
  const std::uint16_t record = kRecordBytes[spec.format];
  const std::uint64_t count =
      spec.declared < 0 ? spec.raw.size() : static_cast<std::uint64_t>(spec.declared);
  std::string bytes(header, '\0');
  bytes.replace(0, 4, "LASF");
  poke<std::uint8_t>(bytes, 24, 1);
  poke<std::uint8_t>(bytes, 25, spec.minor);
  poke<std::uint16_t>(bytes, 94, header);
  poke<std::uint32_t>(bytes, 96, header);
  poke<std::uint8_t>(bytes, 104, static_cast<std::uint8_t>(spec.format | spec.format_flags));
  poke<std::uint16_t>(bytes, 105, record);
  // LAS 1.4 leaves the legacy count at 0 for point formats 6-10.
  poke<std::uint32_t>(bytes, 107, spec.format >= 6 ? 0U : static_cast<std::uint32_t>(count));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& r : spec.raw) {
    for (int a = 0; a < 3; ++a) {
      const double v = r[static_cast<std::size_t>(a)] * spec.scale[a] + spec.offset[a];
      lo[a] = std::min(lo[a], v);
      hi[a] = std::max(hi[a], v);
    }
  }
  for (int a = 0; a < 3; ++a) {
    poke<double>(bytes, 131 + 8 * static_cast<std::size_t>(a), spec.scale[a]);
    poke<double>(bytes, 155 + 8 * static_cast<std::size_t>(a), spec.offset[a]);
    poke<double>(bytes, 179 + 16 * static_cast<std::size_t>(a), hi[a]);
    poke<double>(bytes, 187 + 16 * static_cast<std::size_t>(a), lo[a]);
  }
  if (spec.minor >= 4) poke<std::uint64_t>(bytes, 247, count);
  for (const auto& r : spec.raw) {
    std::string point;
    for (auto v : r) put(point, v);
    point.resize(record, '\x11');  // intensity, returns, GPS time, colour: ignored
    bytes += point;
  }
  return bytes;
}

class LasFormats : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(LasFormats, ScaleAndOffsetAreApplied) {
  LasSpec spec;
  spec.minor = static_cast<std::uint8_t>(GetParam().first);
  spec.format = static_cast<std::uint8_t>(GetParam().second);
  testing::TempDir dir;
  testing::writeFile(dir / "p.las", makeLas(spec));
  const ScanData data = readLas(dir / "p.las", {.units = Units::Metres});
  ASSERT_EQ(data.cloud.size(), spec.raw.size());
  EXPECT_EQ(data.header_points, spec.raw.size());
  EXPECT_EQ(data.format, ScanFormat::Las);
  for (std::size_t i = 0; i < spec.raw.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      const double expected_m =
          spec.raw[i][static_cast<std::size_t>(a)] * spec.scale[a] + spec.offset[a];
      EXPECT_NEAR(data.cloud.world(i)[a], expected_m * 1000.0, 1e-3)
          << "point " << i << " axis " << a;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Versions, LasFormats,
                         ::testing::Values(std::pair{2, 0}, std::pair{2, 1}, std::pair{2, 3},
                                           std::pair{3, 3}, std::pair{4, 6}, std::pair{4, 7},
                                           std::pair{4, 10}));

TEST(LasReader, LazIsRefusedClearly) {
  LasSpec spec;
  spec.format_flags = 0x80;  // LASzip's compression bit
  testing::TempDir dir;
  testing::writeFile(dir / "c.las", makeLas(spec));
  const Error e = errorFrom([&] { (void)readLas(dir / "c.las"); });
  EXPECT_EQ(e.kind(), ErrorKind::Unsupported);
  EXPECT_THAT(e.what(), HasSubstr("LAZ is compressed; decompress it first"));
}

class LasMalformed : public ::testing::Test {
 protected:
  std::string errorFor(const std::string& bytes) {
    testing::writeFile(dir_ / "bad.las", bytes);
    const Error e = errorFrom([&] { (void)readLas(dir_ / "bad.las"); });
    EXPECT_EQ(e.stage(), "io.las");
    EXPECT_THAT(e.what(), HasSubstr("bad.las (LAS)"));
    return e.what();
  }
  testing::TempDir dir_;
};

TEST_F(LasMalformed, Truncated) {
  std::string bytes = makeLas({});
  bytes.resize(bytes.size() - 5);
  EXPECT_THAT(errorFor(bytes), HasSubstr("truncated"));
}

TEST_F(LasMalformed, CountLargerThanTheFileCouldHold) {
  LasSpec spec;
  spec.minor = 4;
  spec.format = 6;
  spec.declared = 4'000'000'000'000LL;  // 64-bit count, refused before allocating
  EXPECT_THAT(errorFor(makeLas(spec)), HasSubstr("4000000000000 points"));
}

TEST_F(LasMalformed, ZeroPoints) {
  LasSpec spec;
  spec.raw.clear();
  EXPECT_THAT(errorFor(makeLas(spec)), HasSubstr("0 points"));
}

TEST_F(LasMalformed, UnknownPointFormat) {
  std::string bytes = makeLas({});
  poke<std::uint8_t>(bytes, 104, 11);
  EXPECT_THAT(errorFor(bytes), HasSubstr("point format 11"));
}

TEST_F(LasMalformed, ShortHeader) {
  EXPECT_THAT(errorFor("LASF" + std::string(50, '\0')), HasSubstr("not a LAS file"));
}

TEST_F(LasMalformed, ZeroScale) {
  LasSpec spec;
  spec.scale.x() = 0.0;
  EXPECT_THAT(errorFor(makeLas(spec)), HasSubstr("scale"));
}

}  // namespace
}  // namespace towerscan::engine
