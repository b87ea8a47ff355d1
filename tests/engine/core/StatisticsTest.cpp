#include "engine/core/Statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace towerscan::engine {
namespace {

TEST(Statistics, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(median(std::vector<double>{5, 1, 3}), 3.0);
  // Even count: the upper of the two middle values (rank n / 2).
  EXPECT_EQ(median(std::vector<double>{4, 1, 3, 2}), 3.0);
  EXPECT_EQ(median(std::vector<double>{7}), 7.0);
  EXPECT_EQ(median(std::vector<double>{}), 0.0);
  EXPECT_EQ(median(std::vector<float>{2.5F, -1.0F, 9.0F}), 2.5);
}

TEST(Statistics, QuantileTakesTheLowerRank) {
  const std::vector<double> v = {50, 10, 40, 20, 30};  // sorted 10 20 30 40 50
  EXPECT_EQ(quantile(v, 0.0), 10.0);
  EXPECT_EQ(quantile(v, 1.0), 50.0);
  EXPECT_EQ(quantile(v, 0.5), 30.0);
  // 0.3 · 4 = 1.2: rank 1; 0.74 · 4 = 2.96: rank 2.
  EXPECT_EQ(quantile(v, 0.3), 20.0);
  EXPECT_EQ(quantile(v, 0.74), 30.0);
  EXPECT_EQ(quantile(std::vector<double>{}, 0.5), 0.0);
  EXPECT_EQ(quantile(std::vector<float>{1.5F, 0.5F}, 1.0), 1.5);
}

TEST(Statistics, RandomInputsAgreeWithASortedCopy) {
  std::mt19937_64 rng(16);
  std::uniform_int_distribution<std::size_t> size(1, 200);
  std::uniform_real_distribution<double> value(-1e3, 1e3);
  std::uniform_real_distribution<double> share(0.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> v(size(rng));
    // Some repeated values, so ties are exercised.
    for (auto& x : v) x = trial % 3 == 0 ? std::round(value(rng) / 100.0) : value(rng);
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(median(v), sorted[sorted.size() / 2]);
    const double q = share(rng);
    const auto rank = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1));
    EXPECT_EQ(quantile(v, q), sorted[rank]) << "q " << q << ", n " << v.size();
  }
}

}  // namespace
}  // namespace towerscan::engine
