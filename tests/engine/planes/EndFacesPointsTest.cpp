#include "engine/planes/EndFacesPoints.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace towerscan::engine::faces_detail {
namespace {

// Above kParallelMinCheap, so that the threads split the range, and not a multiple of 64.
constexpr std::size_t kPoints = 3'000'001;

unsigned bitsOf(std::size_t i) {
  unsigned bits = 0;
  if (i % 2 == 0) bits |= 1u;        // 1.5M indices
  if (i % 1000 == 7) bits |= 2u;     // sparse
  if (i == kPoints - 1) bits |= 4u;  // the last index alone
  return bits;
}

std::vector<std::vector<std::uint32_t>> expectedLists() {
  std::vector<std::vector<std::uint32_t>> expected(4);
  for (std::size_t i = 0; i < kPoints; ++i)
    for (unsigned l = 0; l < 4; ++l)
      if (bitsOf(i) & (1u << l)) expected[l].push_back(static_cast<std::uint32_t>(i));
  return expected;
}

TEST(PointMask, EachListHoldsItsIndicesAscendingWhateverTheThreads) {
  const auto expected = expectedLists();
  ASSERT_TRUE(expected[3].empty());
  for (const int threads : {1, 2, 3}) {
    PointMask mask;
    mask.mark(kPoints, threads, bitsOf);
    for (unsigned l = 0; l < 4; ++l) {
      EXPECT_EQ(mask.count(l), expected[l].size()) << "list " << l;
      EXPECT_EQ(mask.select(l), expected[l]) << "list " << l;
    }
  }
}

TEST(PointMask, ThinnedListTakesEvenlySpacedRanksWhateverTheThreads) {
  const auto expected = expectedLists();
  for (const int threads : {1, 2, 3}) {
    PointMask mask;
    mask.mark(kPoints, threads, bitsOf);
    for (unsigned l = 0; l < 2; ++l) {
      const std::size_t n = expected[l].size();
      for (const std::size_t limit : {std::size_t{1}, std::size_t{997}, n - 1, n, n + 5}) {
        const auto got = mask.select(l, limit);
        ASSERT_EQ(got.size(), std::min(n, limit));
        for (std::size_t k = 0; k < got.size(); ++k)
          ASSERT_EQ(got[k], expected[l][k * n / got.size()]) << l << " " << limit << " " << k;
      }
    }
  }
}

TEST(PointMask, AReusedMaskForgetsTheLongerMarkAndNoPointsGiveEmptyLists) {
  PointMask mask;
  mask.mark(kPoints, 2, [](std::size_t) { return 1u; });
  mask.mark(10, 2, [](std::size_t i) { return i == 3 ? 2u : 0u; });
  EXPECT_EQ(mask.count(0), 0u);
  EXPECT_EQ(mask.select(1), std::vector<std::uint32_t>{3});
  mask.mark(0, 2, [](std::size_t) { return 3u; });
  EXPECT_TRUE(mask.select(0).empty());
  EXPECT_TRUE(mask.select(1, 5).empty());
}

// Against the brute-force neighbour count: a dense patch, a sparse fringe and loose points.
TEST(DropIsolated, KeepsExactlyThePointsWithEnoughNeighboursInOrder) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> dense(0.0f, 400.0f), wide(-300.0f, 700.0f);
  Cloud cloud;
  cloud.origin_mm = Eigen::Vector3d(1e6, 2e6, 3e4);
  for (int k = 0; k < 20000; ++k) cloud.points.emplace_back(dense(rng), dense(rng), 0.5f);
  for (int k = 0; k < 3000; ++k) cloud.points.emplace_back(wide(rng), wide(rng), -0.5f);
  const Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  constexpr double kRadius = 25.0;
  constexpr std::size_t kMin = 3;
  std::vector<std::uint32_t> all(cloud.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<std::uint32_t> expected;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto i : all) {
    std::size_t near = 0;
    for (const auto j : all)
      near += j != i && (cloud.points[j] - cloud.points[i]).head<2>().squaredNorm() <=
                            static_cast<float>(kRadius * kRadius);
    if (near >= kMin) {
      expected.push_back(i);
      sum += cloud.points[i].cast<double>();
    }
  }
  ASSERT_GT(all.size() - expected.size(), 100u);  // some are isolated
  std::vector<std::uint32_t> got = all;
  const Eigen::Vector3d got_sum = dropIsolated(cloud, got, normal, kRadius, kMin);
  EXPECT_EQ(got, expected);
  EXPECT_LT((got_sum - sum).norm(), 1e-6 * sum.norm());
}

}  // namespace
}  // namespace towerscan::engine::faces_detail
