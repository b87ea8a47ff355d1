#include "engine/planes/EndFacesPoints.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace towerscan::engine::faces_detail {
namespace {

// Above kParallelMinCheap, so that the threads split the range, and more than a block of
// 1M indices, so that a list spans two blocks.
constexpr std::size_t kPoints = 3'000'001;

unsigned bitsOf(std::size_t i) {
  unsigned bits = 0;
  if (i % 2 == 0) bits |= 1u;        // 1.5M indices: two blocks
  if (i % 1000 == 7) bits |= 2u;     // sparse
  if (i == kPoints - 1) bits |= 4u;  // the last index alone
  return bits;
}

TEST(SelectByBits, EachListHoldsItsIndicesAscendingWhateverTheThreads) {
  std::vector<std::vector<std::uint32_t>> expected(4);
  for (std::size_t i = 0; i < kPoints; ++i)
    for (unsigned l = 0; l < 4; ++l)
      if (bitsOf(i) & (1u << l)) expected[l].push_back(static_cast<std::uint32_t>(i));
  ASSERT_GT(expected[0].size(), std::size_t{1} << 20);
  ASSERT_TRUE(expected[3].empty());
  for (const int threads : {1, 2, 3}) {
    const auto lists = selectByBits(kPoints, 4, threads, bitsOf);
    ASSERT_EQ(lists.size(), 4u);
    for (std::size_t l = 0; l < 4; ++l) EXPECT_EQ(lists[l], expected[l]) << "list " << l;
  }
}

TEST(SelectByBits, NoPointsGiveEmptyLists) {
  const auto lists = selectByBits(0, 2, 2, [](std::size_t) { return 3u; });
  ASSERT_EQ(lists.size(), 2u);
  EXPECT_TRUE(lists[0].empty());
  EXPECT_TRUE(lists[1].empty());
}

}  // namespace
}  // namespace towerscan::engine::faces_detail
