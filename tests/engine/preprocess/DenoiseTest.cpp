#include "engine/preprocess/Denoise.h"

#include "engine/core/Error.h"
#include "engine/preprocess/VoxelDownsample.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace towerscan::engine {
namespace {

// A square grid patch in the z = 0 plane, `side` points a side at `step` mm.
void addPatch(Cloud& c, float x0, float y0, int side, float step) {
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      c.points.push_back(
          {x0 + step * static_cast<float>(i), y0 + step * static_cast<float>(j), 0.f});
}

DenoiseParams clusteringOnly() {
  DenoiseParams p;
  p.ground.enabled = false;
  p.supports.enabled = false;
  return p;
}

std::vector<std::uint32_t> range(std::uint32_t from, std::uint32_t to) {
  std::vector<std::uint32_t> v(to - from);
  for (auto i = from; i < to; ++i) v[i - from] = i;
  return v;
}

TEST(DenoiseTest, SeparatedClustersOfKnownSizesAreFoundExactly) {
  Cloud c;
  c.origin_mm = {2.5e6, 1.1e6, 3.0e4};
  addPatch(c, 0.f, 0.f, 20, 2.f);    // 400 points, indices 0–399
  addPatch(c, 200.f, 0.f, 15, 2.f);  // 225 points
  addPatch(c, 0.f, 200.f, 10, 2.f);  // 100 points
  const DenoiseResult r = denoise(c, clusteringOnly());
  EXPECT_EQ(r.cluster_count, 3u);
  EXPECT_EQ(r.cluster_sizes, (std::vector<std::size_t>{400, 225, 100}));
  EXPECT_EQ(r.kept_clusters, 1u);
  EXPECT_EQ(r.kept, range(0, 400));
  EXPECT_NEAR(r.removed_fraction, 325.0 / 725.0, 1e-12);
  // Grid spacing is the nearest-neighbour distance; r_i lies in [3σ_p, 4.5σ_p].
  EXPECT_NEAR(r.sigma_p_mm, 2.0, 1e-5);
  EXPECT_GE(r.min_radius_mm, 6.0 - 1e-4);
  EXPECT_LE(r.max_radius_mm, 9.0 + 1e-4);
  EXPECT_LT(r.min_radius_mm, r.max_radius_mm);  // patch borders are less dense
}

TEST(DenoiseTest, IsolatedOutliersAreRemovedAndNearbyFragmentsKept) {
  Cloud c;
  addPatch(c, 0.f, 0.f, 50, 2.f);  // 2500 points
  // A fragment of the same object inside its bounding box, split by a 20 mm gap: kept.
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 4; ++j) c.points.push_back({2.f * float(i), 2.f * float(j), 20.f});
  // Isolated outliers inside and below its bounding box, ≥ 20 mm from anything: removed.
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 6; ++j)
      c.points.push_back({5.f + 20.f * float(i), 5.f + 20.f * float(j), j < 5 ? 40.f : -30.f});
  const DenoiseResult r = denoise(c, clusteringOnly());
  EXPECT_EQ(r.kept, range(0, 2660));
  EXPECT_EQ(r.kept_clusters, 2u);
  EXPECT_EQ(r.cluster_count, 2u + 30u);
}

TEST(DenoiseTest, SpacingScaleIgnoresOutliersThatOutnumberTheSurface) {
  Cloud c;
  addPatch(c, 0.f, 0.f, 50, 2.f);  // 2500 points
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<float> u(200.f, 1200.f);
  for (int i = 0; i < 4000; ++i) c.points.push_back({u(rng), u(rng), u(rng)});
  const DenoiseResult r = denoise(c, clusteringOnly());
  EXPECT_NEAR(r.sigma_p_mm, 2.0, 1e-4);
  EXPECT_EQ(r.kept, range(0, 2500));
}

TEST(DenoiseTest, DensityOrderedSeedingIsDeterministic) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> u(0.f, 300.f);
  std::normal_distribution<float> noise(0.f, 0.5f);
  Cloud c;
  for (int i = 0; i < 20000; ++i) c.points.push_back({u(rng), u(rng), noise(rng)});
  for (int i = 0; i < 2000; ++i) c.points.push_back({u(rng), u(rng), 10.f + u(rng)});
  DenoiseParams p = clusteringOnly();
  p.threads = 1;
  const DenoiseResult one = denoise(c, p);
  p.threads = 2;
  const DenoiseResult two = denoise(c, p);
  const DenoiseResult again = denoise(c, p);
  EXPECT_EQ(one.kept, two.kept);
  EXPECT_EQ(two.kept, again.kept);
  EXPECT_EQ(one.cluster_sizes, two.cluster_sizes);
  EXPECT_DOUBLE_EQ(one.rho_max, two.rho_max);
  EXPECT_GT(one.kept.size(), 19000u);
  EXPECT_LT(one.kept.size(), 21000u);
}

// A hollow box (2000 × 1000 × 800 mm, walls at 10 mm spacing, ring end faces) on four 300 mm
// supports on a 6 × 5 m ground (20 mm spacing), a clutter cube beside it, and uniform
// outliers. Labels say what each point is.
enum Part : int { kBox, kGround, kSupport, kClutter, kOutlier };
struct Scene {
  Cloud cloud;
  std::vector<Part> part;
};

Scene boxOnGround(bool with_ground, std::uint64_t seed) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.f, 1.f);
  auto add = [&](const Eigen::Vector3f& p, Part part) {
    s.cloud.points.push_back(p + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
    s.part.push_back(part);
  };
  // An axis-aligned box's surface sampled on a grid of `step`; top and bottom are rings
  // `ring` wide like a thin-walled section's end faces (0: solid, < 0: none).
  auto addBox = [&](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float step, Part part,
                    float ring) {
    for (int axis = 0; axis < 3; ++axis) {
      if (axis == 2 && ring < 0) continue;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (float u = lo[a]; u <= hi[a]; u += step)
        for (float v = lo[b]; v <= hi[b]; v += step)
          for (const float w : {lo[axis], hi[axis]}) {
            if (axis == 2 && ring > 0 && u > lo[a] + ring && u < hi[a] - ring && v > lo[b] + ring &&
                v < hi[b] - ring)
              continue;
            Eigen::Vector3f p;
            p[axis] = w;
            p[a] = u;
            p[b] = v;
            add(p, part);
          }
    }
  };
  addBox({0, 0, 300}, {2000, 1000, 1100}, 10.f, kBox, 60.f);
  for (const auto& corner : {Eigen::Vector2f(100, 100), Eigen::Vector2f(1800, 100),
                             Eigen::Vector2f(100, 800), Eigen::Vector2f(1800, 800)})
    addBox({corner.x(), corner.y(), 0}, {corner.x() + 100, corner.y() + 100, 300}, 10.f, kSupport,
           false);
  if (with_ground) {
    for (float x = -2000; x <= 4000; x += 20)
      for (float y = -2000; y <= 3000; y += 20) add({x, y, 0}, kGround);
    addBox({3000, 0, 0}, {3300, 300, 300}, 10.f, kClutter, 0.f);
    std::uniform_real_distribution<float> ux(-2000, 4000), uy(-2000, 3000), uz(30, 1500);
    for (int i = 0; i < 5000; ++i) add({ux(rng), uy(rng), uz(rng)}, kOutlier);
  }
  return s;
}

std::array<double, 5> keptShare(const Scene& s, const std::vector<std::uint32_t>& kept) {
  std::array<double, 5> total{}, in{};
  for (const auto p : s.part) total[p] += 1;
  for (const auto i : kept) in[s.part[i]] += 1;
  for (int p = 0; p < 5; ++p) in[p] = total[p] > 0 ? in[p] / total[p] : 0.0;
  return in;
}

TEST(DenoiseTest, BoxIsKeptAndGroundSupportsClutterRemoved) {
  const Scene s = boxOnGround(true, 21);
  DenoiseParams p;
  p.threads = 2;
  const DenoiseResult r = denoise(s.cloud, p);
  ASSERT_TRUE(r.ground_found);
  EXPECT_GT(r.ground.normal.z(), 0.9999);
  EXPECT_NEAR(r.ground.signedDistance(s.cloud.world(0)), 300.0, 5.0);  // a box point
  const auto share = keptShare(s, r.kept);
  EXPECT_GT(share[kBox], 0.995);
  EXPECT_LT(share[kGround], 0.001);
  EXPECT_LT(share[kSupport], 0.35);  // only the stubs within a slice of the box
  EXPECT_EQ(share[kClutter], 0.0);
  EXPECT_LT(share[kOutlier], 0.05);
  EXPECT_GT(r.support_cut_mm, 150.0);
  EXPECT_LT(r.support_cut_mm, 300.0);
  EXPECT_GT(r.removed_fraction, 0.4);
}

TEST(DenoiseTest, CroppedScanKeepsItsLowerFace) {
  const Scene s = boxOnGround(false, 22);
  const DenoiseResult r = denoise(s.cloud, {});
  EXPECT_FALSE(r.ground_found);
  EXPECT_FALSE(r.warnings.empty());
  EXPECT_GT(keptShare(s, r.kept)[kBox], 0.999);
}

TEST(DenoiseTest, RunsOnAVoxelisedCloudAndMapsBack) {
  const Scene s = boxOnGround(true, 23);
  const VoxelResult v = voxelDownsample(s.cloud, {.leaf_mm = 20.0, .threads = 2});
  DenoiseParams p;
  p.threads = 2;
  const DenoiseResult r = denoise(v.cloud, p);
  const std::vector<std::uint32_t> full = expandToInput(v, r.kept, 2);
  const auto share = keptShare(s, full);
  EXPECT_GT(share[kBox], 0.99);
  EXPECT_LT(share[kGround], 0.01);
  EXPECT_EQ(share[kClutter], 0.0);
}

TEST(DenoiseTest, TheSegmentIsABodyNotALargerWall) {
  Cloud c;
  // A 2 m × 2 m wall at 20 mm spacing (10,201 points) far from a 400 mm cube's surface
  // at 10 mm (fewer points).
  for (int i = 0; i <= 100; ++i)
    for (int j = 0; j <= 100; ++j) c.points.push_back({20.f * float(i), 5000.f, 20.f * float(j)});
  const auto wall = static_cast<std::uint32_t>(c.size());
  for (int axis = 0; axis < 3; ++axis)
    for (int i = 0; i <= 40; ++i)
      for (int j = 0; j <= 40; ++j)
        for (const float w : {0.f, 400.f}) {
          LocalPoint p;
          p[axis] = w;
          p[(axis + 1) % 3] = 10.f * float(i);
          p[(axis + 2) % 3] = 10.f * float(j);
          c.points.push_back(p);
        }
  ASSERT_LT(c.size() - wall, wall);
  const DenoiseResult r = denoise(c, clusteringOnly());
  ASSERT_FALSE(r.kept.empty());
  EXPECT_EQ(r.kept.front(), wall);
  EXPECT_EQ(r.kept.size(), c.size() - wall);
}

TEST(DenoiseTest, InvalidInputThrowsNamingTheStage) {
  try {
    (void)denoise(Cloud{}, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "preprocess.denoise");
  }
  Cloud tiny;
  addPatch(tiny, 0, 0, 3, 1.f);
  EXPECT_THROW((void)denoise(tiny, clusteringOnly()), Error);
  DenoiseParams bad = clusteringOnly();
  bad.radius_factor = 0.0;
  Cloud ok;
  addPatch(ok, 0, 0, 10, 1.f);
  EXPECT_THROW((void)denoise(ok, bad), Error);
}

}  // namespace
}  // namespace towerscan::engine
