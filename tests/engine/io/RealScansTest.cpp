// The public real scans in tests/data/real: counts and bounds from its expected.json.
#include "engine/io/ScanReader.h"

#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <optional>

namespace towerscan::engine {
namespace {

struct RealScan {
  const char* file;
  ScanFormat format;
  std::size_t points;
  std::size_t header_points;
  std::optional<std::array<double, 6>> bbox_m;  // min x y z, max x y z
};

// Copied from tests/data/real/expected.json (bounds rounded to 0.1 mm there, 1 cm for the E57).
const std::vector<RealScan> kScans = {
    {"mOSD_learn5_boxes.pcd", ScanFormat::Pcd, 199001, 307200,
     std::array{-0.4767, -0.4417, 0.4910, 0.4502, 0.2719, 1.3960}},
    {"mOSD_test16_stacked_boxes.pcd", ScanFormat::Pcd, 187775, 307200,
     std::array{-0.4457, -0.3553, 0.5290, 0.4863, 0.2806, 1.3210}},
    {"pcl_office1.pcd", ScanFormat::Pcd, 254456, 307200,
     std::array{-2.6455, -2.1964, 1.8330, 1.5044, 1.5812, 5.3640}},
    {"pcl_pairwise_capture0001.pcd", ScanFormat::Pcd, 249647, 307200,
     std::array{-1.7228, -1.1953, 1.5120, 1.2234, 0.7810, 3.1570}},
    {"pcl_room_scan1.pcd", ScanFormat::Pcd, 112586, 112586,
     std::array{-13.7998, -6.4928, -1.3517, 15.4471, 7.9796, 1.7091}},
    {"pdal_sample_c.las", ScanFormat::Las, 14408, 14408, std::nullopt},
    {"pdal_1.2-with-color_FORMAT-ONLY.ptx", ScanFormat::Ptx, 1065, 1065, std::nullopt},
    {"pumpAVisualReferenceImage.e57", ScanFormat::E57, 155201, 155201,
     std::array{-2.90, -5.30, -1.90, 1.72, -0.79, 1.84}},
};

class RealScans : public ::testing::TestWithParam<RealScan> {};

TEST_P(RealScans, CountsAndBoundsMatchExpected) {
  const RealScan& scan = GetParam();
  const ScanData data = readScan(testing::realDataDir() / scan.file, {.units = Units::Metres});
  EXPECT_EQ(data.format, scan.format);
  EXPECT_EQ(data.cloud.size(), scan.points);
  EXPECT_EQ(data.header_points, scan.header_points);
  EXPECT_EQ(data.dropped_nonfinite, scan.header_points - scan.points);
  EXPECT_EQ(data.stations, 1U);
  if (scan.bbox_m) {
    const Bounds bounds = boundsOf(data.cloud);
    const double tolerance_mm = scan.format == ScanFormat::E57 ? 5.0 : 0.06;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(bounds.min_mm[a], (*scan.bbox_m)[static_cast<std::size_t>(a)] * 1000.0,
                  tolerance_mm);
      EXPECT_NEAR(bounds.max_mm[a], (*scan.bbox_m)[static_cast<std::size_t>(a) + 3] * 1000.0,
                  tolerance_mm);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealScans, ::testing::ValuesIn(kScans),
                         [](const auto& param_info) {
                           std::string name = param_info.param.file;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(RealScans, LasExtentMatchesSources) {
  // SOURCES.md: X 674521.9..674605.3, Y 1206740.1..1206815.0, Z 627.5..656.2 (file units).
  const ScanData data = readScan(testing::realDataDir() / "pdal_sample_c.las");
  const Bounds bounds = boundsOf(data.cloud);
  EXPECT_NEAR(bounds.min_mm.x(), 674521.9, 0.06);
  EXPECT_NEAR(bounds.max_mm.x(), 674605.3, 0.06);
  EXPECT_NEAR(bounds.min_mm.y(), 1206740.1, 0.06);
  EXPECT_NEAR(bounds.max_mm.y(), 1206815.0, 0.06);
  EXPECT_NEAR(bounds.min_mm.z(), 627.5, 0.06);
  EXPECT_NEAR(bounds.max_mm.z(), 656.2, 0.06);
}

TEST(RealScans, PtxFirstPointAndIdentityTransform) {
  // The file's numbers, taken as mm here (PTX's own default is metres).
  const ScanData data = readScan(testing::realDataDir() / "pdal_1.2-with-color_FORMAT-ONLY.ptx",
                                 {.units = Units::Millimetres});
  ASSERT_FALSE(data.cloud.empty());
  EXPECT_LT((data.cloud.world(0) - Eigen::Vector3d(637012.24, 849028.31, 431.66)).norm(), 1e-3);
}

}  // namespace
}  // namespace towerscan::engine
