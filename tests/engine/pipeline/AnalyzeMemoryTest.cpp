// Memory of analyzeScan per point (issue 14: ≤ 48 bytes a point at the peak, so that 400M
// points fit in 24 GiB), counted by the test's operator new (tests/support/HeapCounter), not
// timed: the same input gives the same bytes on every run. The per-point cost is the slope
// between two sizes of the same dense-faced scene, so the fixed costs (plane sample, voxels
// of the budget, KD-trees of bounded samples) cancel, and a regression to 64-bit indices,
// a second copy of the cloud or a sort buffer over every point shows in it.
#include "engine/core/Cloud.h"
#include "engine/pipeline/Analyze.h"
#include "engine/planes/EndFaces.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/support/HeapCounter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <utility>

namespace towerscan::engine {
namespace {

using testing::liveHeapBytes;
using testing::peakHeapBytes;
using testing::resetPeakHeapBytes;

struct MemoryRun {
  std::size_t points = 0;
  std::size_t face_points = 0;
  /// Peak heap bytes of each stage, the cloud included.
  std::map<std::string, std::size_t> stage_bytes;
  [[nodiscard]] std::size_t peak() const {
    std::size_t most = 0;
    for (const auto& [stage, bytes] : stage_bytes) most = std::max(most, bytes);
    return most;
  }
};

std::size_t cloudBytes(const Cloud& cloud) {
  return cloud.points.capacity() * sizeof(LocalPoint) +
         cloud.station.capacity() * sizeof(std::uint16_t);
}

// Segment N's scan, its upper end face made dense.
MemoryRun analyseDenseScan(std::size_t points) {
  SynthParams synth;
  synth.points = points;
  synth.seed = 5;
  synth.labels = true;
  SynthScan scan = std::move(synthesizePair(synth).upper);
  Cloud cloud = std::move(scan.cloud);
  // A dense end face (1-2 mm): 60 more copies of every end-face point, moved by up to 3 mm
  // within the face plane, put a fifth or more of the scan on the face.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> shift(-3.f, 3.f);
  const std::size_t drawn = cloud.size();
  for (std::size_t i = 0; i < drawn; ++i) {
    if (scan.labels[i] != SynthSurface::EndFace) continue;
    for (int k = 0; k < 60; ++k) {
      cloud.points.push_back(cloud.points[i] + LocalPoint(shift(rng), shift(rng), 0.f));
      if (!cloud.station.empty()) cloud.station.push_back(cloud.station[i]);
    }
  }
  cloud.points.shrink_to_fit();  // as a reader leaves it
  cloud.station.shrink_to_fit();
  scan = {};
  MemoryRun run;
  run.points = cloud.size();
  const std::size_t base = liveHeapBytes() - cloudBytes(cloud);
  std::string stage = "start";
  const auto close = [&] {
    auto& bytes = run.stage_bytes[stage];
    bytes = std::max(bytes, peakHeapBytes() - base);
  };
  const AnalysisParams params;
  resetPeakHeapBytes();
  const ScanAnalysis analysis =
      analyzeScan(std::move(cloud), params, {.threads = 1}, [&](std::string_view next, double) {
        close();
        stage = std::string(next);
        resetPeakHeapBytes();
        return true;
      });
  close();
  for (const auto* face : {&analysis.upper, &analysis.lower})
    if (face->has_value()) run.face_points += (*face)->face_points;
  return run;
}

std::string describe(const MemoryRun& small, const MemoryRun& large) {
  std::string out;
  for (const auto& [stage, bytes] : large.stage_bytes) {
    const double slope =
        (static_cast<double>(bytes) - static_cast<double>(small.stage_bytes.at(stage))) /
        static_cast<double>(large.points - small.points);
    out += stage + ": " + std::to_string(bytes / large.points) + " B/point at " +
           std::to_string(large.points) + ", slope " + std::to_string(slope) + " B/point; ";
  }
  return out;
}

TEST(AnalyzeMemory, PerPointBuffersStaySmall) {
  if (!testing::heapCounterActive()) GTEST_SKIP() << "sanitizer build: operator new not counted";
  const MemoryRun small = analyseDenseScan(300000);
  const MemoryRun large = analyseDenseScan(900000);
  ASSERT_GT(large.points, 2 * small.points);
  // The scene is dense-faced: a fifth or more of the points lie on the end faces.
  EXPECT_GT(5 * large.face_points, large.points);
  const auto slope = [&](const std::string& stage) {
    return (static_cast<double>(large.stage_bytes.at(stage)) -
            static_cast<double>(small.stage_bytes.at(stage))) /
           static_cast<double>(large.points - small.points);
  };
  // The 14-byte cloud (points and station) and the 4-byte point -> voxel map, with room
  // for the hash tables; a second copy of the cloud (+12) or sort pairs (+32) exceed it.
  EXPECT_LT(slope("preprocess"), 20.0) << describe(small, large);
  // The cloud and the faces' per-point heights and flags, and the face's own points:
  // 64-bit indices, double heights or a copy of the cloud exceed it.
  EXPECT_LT(slope("faces"), 32.0) << describe(small, large);
  // Issue 14's whole budget: 48 bytes a point at every stage's peak, the cloud included
  // (N_max >= 400M in 24 GiB); the contour's triangulation of every face point took 69.
  for (const auto& [stage, bytes] : large.stage_bytes)
    EXPECT_LT(static_cast<double>(bytes) / static_cast<double>(large.points), 48.0)
        << stage << ": " << describe(small, large);
}

TEST(AnalyzeMemory, ConsumingTheCloudGivesTheSameReport) {
  SynthParams synth;
  synth.points = 200000;
  synth.seed = 7;
  const Cloud cloud = synthesizePair(synth).upper.cloud;
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis kept = analyzeScan(cloud, params, run);
  Cloud consumed = cloud;
  const ScanAnalysis in_place = analyzeScan(std::move(consumed), params, run);
  EXPECT_EQ(in_place.kept_points, kept.kept_points);
  EXPECT_EQ(in_place.removed_fraction, kept.removed_fraction);
  ASSERT_TRUE(kept.upper.has_value());
  ASSERT_TRUE(in_place.upper.has_value());
  EXPECT_EQ(in_place.upper->face_points, kept.upper->face_points);
  for (std::size_t c = 0; c < 4; ++c)
    EXPECT_EQ(in_place.upper->corners[c].position_mm, kept.upper->corners[c].position_mm);
}

TEST(AnalyzeMemory, PerPointRecordsKeepTheirSize) {
  // Float points around a double origin, 32-bit indices and voxel ids.
  EXPECT_EQ(sizeof(LocalPoint), 12u);
  EXPECT_EQ(sizeof(Cloud{}.station[0]), 2u);
  EXPECT_EQ(sizeof(VoxelResult{}.point_voxel[0]), 4u);
  EXPECT_EQ(sizeof(EndFace{}.indices[0]), 4u);
}

}  // namespace
}  // namespace towerscan::engine
