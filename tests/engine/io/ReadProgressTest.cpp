// ReadParams::progress: the readers report the share of points read every 262,144 points
// and stop when it returns false.

#include "engine/core/Error.h"
#include "engine/io/PlyWriter.h"
#include "engine/io/ScanReader.h"
#include "engine/io/XyzWriter.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace towerscan::engine {
namespace {

Cloud grid(std::size_t n) {
  Cloud cloud;
  cloud.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.points.emplace_back(static_cast<float>(i % 1000), static_cast<float>(i / 1000), 0.0f);
  }
  return cloud;
}

struct Calls {
  std::vector<std::string> stages;
  std::vector<double> shares;
};

ReadParams recording(Calls& calls, bool keep_going = true) {
  ReadParams params;
  params.progress = [&calls, keep_going](std::string_view stage, double share) {
    calls.stages.emplace_back(stage);
    calls.shares.push_back(share);
    return keep_going;
  };
  return params;
}

TEST(ReadProgressTest, PlyReportsTheShareReadEveryStride) {
  testing::TempDir dir;
  const auto path = dir / "grid.ply";
  writePly(path, grid(600000), {});
  Calls calls;
  const ScanData data = readScan(path, recording(calls));
  EXPECT_EQ(data.cloud.size(), 600000U);
  ASSERT_EQ(calls.shares.size(), 2U);  // at 262,144 and 524,288 points
  EXPECT_EQ(calls.stages, (std::vector<std::string>{"read", "read"}));
  EXPECT_NEAR(calls.shares[0], 262144.0 / 600000.0, 1e-12);
  EXPECT_NEAR(calls.shares[1], 524288.0 / 600000.0, 1e-12);
}

TEST(ReadProgressTest, FalseCancelsTheRead) {
  testing::TempDir dir;
  const auto path = dir / "grid.xyz";
  writeXyz(path, grid(300000), {});
  Calls calls;
  try {
    (void)readScan(path, recording(calls, false));
    FAIL() << "the read went on";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Cancelled);
  }
  EXPECT_EQ(calls.shares.size(), 1U);
}

TEST(ReadProgressTest, SmallFilesAndNoCallbackReadAsBefore) {
  testing::TempDir dir;
  const auto path = dir / "small.ply";
  writePly(path, grid(1000), {});
  Calls calls;
  EXPECT_EQ(readScan(path, recording(calls)).cloud.size(), 1000U);
  EXPECT_TRUE(calls.shares.empty());
  EXPECT_EQ(readScan(path).cloud.size(), 1000U);
}

}  // namespace
}  // namespace towerscan::engine
