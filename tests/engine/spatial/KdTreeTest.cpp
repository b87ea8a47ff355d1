#include "engine/spatial/KdTree.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>
#include <vector>

namespace towerscan::engine {
namespace {

std::vector<LocalPoint> randomPoints(std::size_t n, std::uint64_t seed, float extent_mm) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, extent_mm);
  std::vector<LocalPoint> pts(n);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  return pts;
}

std::vector<float> sortedSqDistances(const std::vector<LocalPoint>& pts, const LocalPoint& q) {
  std::vector<float> d(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) d[i] = (pts[i] - q).squaredNorm();
  std::sort(d.begin(), d.end());
  return d;
}

class KdTreeBruteForce : public ::testing::TestWithParam<std::size_t> {};

TEST_P(KdTreeBruteForce, KnnMatchesLinearScan) {
  const std::size_t n = GetParam();
  const auto pts = randomPoints(n, 42 + n, 1000.f);
  const KdTree tree(pts);
  ASSERT_EQ(tree.size(), n);
  const auto queries = randomPoints(50, 7, 1000.f);
  for (const auto& q : queries) {
    const auto brute = sortedSqDistances(pts, q);
    const std::size_t k = std::min<std::size_t>(12, n);
    const Neighbours nb = tree.knn(q, k);
    ASSERT_EQ(nb.indices.size(), k);
    for (std::size_t j = 0; j < k; ++j) {
      EXPECT_FLOAT_EQ(nb.sq_distances_mm2[j], brute[j]);
      EXPECT_FLOAT_EQ((pts[nb.indices[j]] - q).squaredNorm(), nb.sq_distances_mm2[j]);
    }
  }
}

TEST_P(KdTreeBruteForce, RadiusMatchesLinearScan) {
  const std::size_t n = GetParam();
  const auto pts = randomPoints(n, 99 + n, 1000.f);
  const KdTree tree(pts);
  const auto queries = randomPoints(50, 8, 1000.f);
  for (const auto& q : queries) {
    const float r = 150.f;
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = 0; i < n; ++i)
      if ((pts[i] - q).squaredNorm() <= r * r) expected.push_back(i);
    Neighbours nb = tree.radius(q, r);
    EXPECT_TRUE(std::is_sorted(nb.sq_distances_mm2.begin(), nb.sq_distances_mm2.end()));
    EXPECT_EQ(tree.countWithin(q, r), expected.size());
    std::sort(nb.indices.begin(), nb.indices.end());
    EXPECT_EQ(nb.indices, expected);
  }
}

TEST_P(KdTreeBruteForce, BoundedKnnMatchesLinearScan) {
  const std::size_t n = GetParam();
  const auto pts = randomPoints(n, 5 + n, 1000.f);
  const KdTree tree(pts);
  const auto queries = randomPoints(50, 9, 1000.f);
  const float bound = 120.f;
  for (const auto& q : queries) {
    auto brute = sortedSqDistances(pts, q);
    std::erase_if(brute, [&](float d2) { return d2 >= bound * bound; });
    const std::size_t k = 8;
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
    const std::size_t found = tree.knnWithin(q, k, bound, idx.data(), d2.data());
    ASSERT_EQ(found, std::min(k, brute.size()));
    for (std::size_t j = 0; j < found; ++j) EXPECT_FLOAT_EQ(d2[j], brute[j]);
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, KdTreeBruteForce, ::testing::Values(1, 7, 100, 5000, 40000));

TEST(KdTreeTest, RadiusIncludesPointsExactlyOnTheSphere) {
  const std::vector<LocalPoint> pts = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {5, 5, 5}};
  const KdTree tree(pts);
  const Neighbours nb = tree.radius({0, 0, 0}, 2.f);
  EXPECT_EQ(nb.indices, (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(tree.countWithin({0, 0, 0}, 3.f), 3u);
  EXPECT_EQ(tree.countWithin({0, 0, 0}, 10.f, 2), 2u);
}

TEST(KdTreeTest, KnnReturnsFewerWhenTheTreeIsSmall) {
  const std::vector<LocalPoint> pts = {{0, 0, 0}, {1, 0, 0}};
  const KdTree tree(pts);
  const Neighbours nb = tree.knn({0.9f, 0, 0}, 5);
  EXPECT_EQ(nb.indices, (std::vector<std::uint32_t>{1, 0}));
  const std::vector<LocalPoint> none;
  const KdTree empty(none);
  EXPECT_TRUE(empty.knn({0, 0, 0}, 3).indices.empty());
  EXPECT_TRUE(empty.radius({0, 0, 0}, 3.f).indices.empty());
}

TEST(KdTreeTest, ConcurrentQueriesAgreeWithSerialOnes) {
  const auto pts = randomPoints(20000, 5, 500.f);
  const KdTree tree(pts);
  const auto queries = randomPoints(2000, 6, 500.f);
  std::vector<std::uint32_t> serial(queries.size()), parallel(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) serial[i] = tree.knn(queries[i], 1).indices[0];
  // Two threads query the same tree at once, each over half the queries.
  auto work = [&](std::size_t begin, std::size_t end) {
    Neighbours nb;
    for (std::size_t i = begin; i < end; ++i) {
      (void)tree.radius(queries[i], 40.f, nb);
      parallel[i] = tree.knn(queries[i], 1).indices[0];
    }
  };
  std::thread a(work, 0, queries.size() / 2);
  std::thread b(work, queries.size() / 2, queries.size());
  a.join();
  b.join();
  EXPECT_EQ(serial, parallel);
}

TEST(KdTree2dTest, NearestAndRadiusMatchLinearScan) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  std::vector<Eigen::Vector2d> pts(3000), queries(200);
  for (auto& p : pts) p = {u(rng), u(rng)};
  for (auto& q : queries) q = {u(rng), u(rng)};
  const KdTree2d tree(pts);
  const auto dists = nearestDistances(tree, queries, 2);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    double best = 1e300;
    std::vector<std::uint32_t> within;
    for (std::uint32_t j = 0; j < pts.size(); ++j) {
      const double d = (pts[j] - queries[i]).norm();
      best = std::min(best, d);
      if (d <= 30.0) within.push_back(j);
    }
    EXPECT_DOUBLE_EQ(tree.nearest(queries[i]).distance_mm, best);
    EXPECT_DOUBLE_EQ(dists[i], best);
    auto nb = tree.radius(queries[i], 30.0);
    std::sort(nb.indices.begin(), nb.indices.end());
    EXPECT_EQ(nb.indices, within);
    EXPECT_EQ(tree.countWithin(queries[i], 30.0), within.size());
    const auto k = tree.knn(queries[i], 4);
    ASSERT_EQ(k.indices.size(), 4u);
    EXPECT_DOUBLE_EQ(std::sqrt(k.sq_distances_mm2[0]), best);
  }
}

TEST(KdTree2dTest, EmptyTreeThrowsOnNearest) {
  const std::vector<Eigen::Vector2d> none;
  const KdTree2d tree(none);
  EXPECT_THROW((void)tree.nearest({0, 0}), Error);
}

}  // namespace
}  // namespace towerscan::engine
