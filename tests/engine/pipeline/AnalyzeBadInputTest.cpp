#include "engine/core/Error.h"
#include "engine/pipeline/Analyze.h"

#include <gtest/gtest.h>

#include <random>

namespace towerscan::engine {
namespace {

std::string stageOfFailure(const Cloud& cloud, const ProgressFn& progress = {}) {
  try {
    (void)analyzeScan(cloud, {}, {}, progress);
  } catch (const Error& e) {
    return e.stage();
  }
  return "no error";
}

TEST(AnalyzeBadInput, EmptyScanFailsInPreprocess) {
  EXPECT_EQ(stageOfFailure(Cloud{}), "preprocess");
}

TEST(AnalyzeBadInput, TinyScanFailsInPreprocess) {
  Cloud cloud;
  for (int i = 0; i < 20; ++i) cloud.points.emplace_back(float(i), 0.0f, 0.0f);
  EXPECT_EQ(stageOfFailure(cloud), "preprocess");
}

TEST(AnalyzeBadInput, NoiseHasNoEndFace) {
  Cloud cloud;
  cloud.origin_mm = {2.5e6, 1.1e6, 3e4};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-5000.0f, 5000.0f);
  for (int i = 0; i < 20000; ++i) cloud.points.emplace_back(u(rng), u(rng), u(rng));
  EXPECT_EQ(stageOfFailure(cloud), "faces");
}

TEST(AnalyzeBadInput, CancellingStopsAtTheStageBoundary) {
  Cloud cloud;
  for (int i = 0; i < 5000; ++i) cloud.points.emplace_back(float(i), float(i % 7), 0.0f);
  std::vector<std::string> seen;
  try {
    (void)analyzeScan(cloud, {}, {}, [&](std::string_view stage, double) {
      seen.emplace_back(stage);
      return stage != "faces";
    });
    FAIL() << "expected cancellation";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Cancelled);
    EXPECT_EQ(e.stage(), "faces");
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"preprocess", "faces"}));
}

}  // namespace
}  // namespace towerscan::engine
