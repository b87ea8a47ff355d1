// Denoising on synthetic segment scans (engine/synth), whose labels say what each point is.
#include "engine/preprocess/Denoise.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <array>

namespace towerscan::engine {
namespace {

std::array<double, kSynthSurfaceCount> keptShare(const SynthScan& scan,
                                                 const std::vector<std::uint32_t>& kept) {
  std::array<double, kSynthSurfaceCount> total{}, in{};
  for (const auto l : scan.labels) total[static_cast<std::size_t>(l)] += 1;
  for (const auto i : kept) in[static_cast<std::size_t>(scan.labels[i])] += 1;
  for (std::size_t s = 0; s < kSynthSurfaceCount; ++s) in[s] = total[s] > 0 ? in[s] / total[s] : 0;
  return in;
}

TEST(DenoiseSynthTest, KeepsBothEndFacesAndDropsGroundWallsClutterAndSupports) {
  SynthParams sp;
  sp.points = 300'000;
  sp.labels = true;
  sp.threads = 2;
  sp = chamferedTurnedTiltedOffset(sp);
  const SynthPair pair = synthesizePair(sp);
  for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
    const VoxelResult voxels = voxelDownsample(scan->cloud, {.leaf_mm = 20.0, .threads = 2});
    DenoiseParams dp;
    dp.threads = 2;
    const DenoiseResult r = denoise(voxels.cloud, dp);
    EXPECT_TRUE(r.ground_found);
    const auto share = keptShare(*scan, expandToInput(voxels, r.kept, 2));
    auto at = [&](SynthSurface s) { return share[static_cast<std::size_t>(s)]; };
    EXPECT_GT(at(SynthSurface::EndFace), 0.98);
    EXPECT_GT(at(SynthSurface::OuterWall), 0.7);
    EXPECT_LT(at(SynthSurface::Ground), 0.001);
    EXPECT_EQ(at(SynthSurface::HallWall), 0.0);
    EXPECT_LT(at(SynthSurface::Clutter), 0.01);
    EXPECT_LT(at(SynthSurface::Support), 0.2);
    EXPECT_LT(at(SynthSurface::Outlier), 0.08);
  }
}

}  // namespace
}  // namespace towerscan::engine
