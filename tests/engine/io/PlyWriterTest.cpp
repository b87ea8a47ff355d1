#include "engine/io/PlyWriter.h"

#include "engine/core/Error.h"
#include "engine/io/PlyReader.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using ::testing::HasSubstr;

Cloud sampleCloud(const Eigen::Vector3d& origin_mm) {
  Cloud cloud;
  cloud.origin_mm = origin_mm;
  cloud.points = {{0.0F, 0.0F, 0.0F}, {12'600.125F, -8'400.5F, 6'000.25F}, {-1.5F, 2.75F, -3.0F}};
  return cloud;
}

class PlyRoundTrip : public ::testing::TestWithParam<std::tuple<PlyEncoding, bool>> {};

TEST_P(PlyRoundTrip, WriteThenRead) {
  const auto [encoding, doubles] = GetParam();
  testing::TempDir dir;
  const Cloud cloud = sampleCloud({1000.0, -2000.0, 500.0});
  writePly(dir / "rt.ply", cloud, {.encoding = encoding, .double_precision = doubles});
  const std::string text = testing::readFile(dir / "rt.ply");
  EXPECT_THAT(text, HasSubstr(doubles ? "property double x" : "property float x"));
  const ScanData data = readPly(dir / "rt.ply");
  ASSERT_EQ(data.cloud.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_LT((data.cloud.world(i) - cloud.world(i)).norm(), doubles ? 1e-6 : 2e-3) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlyRoundTrip,
                         ::testing::Combine(::testing::Values(PlyEncoding::BinaryLittleEndian,
                                                              PlyEncoding::BinaryBigEndian,
                                                              PlyEncoding::Ascii),
                                            ::testing::Bool()));

TEST(PlyWriter, FarCloudsAreWrittenAsDoubleEvenWhenFloatIsAsked) {
  testing::TempDir dir;
  const Cloud cloud = sampleCloud({4'512'345.678, 6'789'012.345, 123'456.789});
  writePly(dir / "far.ply", cloud);
  EXPECT_THAT(testing::readFile(dir / "far.ply"), HasSubstr("property double x"));
  const ScanData data = readPly(dir / "far.ply");
  ASSERT_EQ(data.cloud.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_LT((data.cloud.world(i) - cloud.world(i)).norm(), 1e-3) << i;
  }
}

TEST(PlyWriter, UnwritablePathThrows) {
  EXPECT_THROW(writePly("/nonexistent-dir/x.ply", sampleCloud({0, 0, 0})), Error);
}

}  // namespace
}  // namespace towerscan::engine
