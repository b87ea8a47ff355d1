#pragma once
/// The end-face stage's linear passes over the whole cloud (EndFaces.cpp): the points a test
/// selects, collected in parallel but in index order, and the face points' isolation test.

#include "engine/core/Cloud.h"
#include "engine/core/HugePages.h"
#include "engine/spatial/Parallel.h"

#include <Eigen/Core>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace towerscan::engine::faces_detail {

/// body(t, begin, end) for the t-th of `ranges` contiguous ranges of [0, n), one thread each.
void forEachRange(std::size_t n, int ranges,
                  const std::function<void(int, std::size_t, std::size_t)>& body);

/// For each of `lists` tests, the indices i < n it passes, ascending: bit l of bits(i) says
/// whether i passes test l. One pass over the points; each thread takes one contiguous
/// range and the ranges are joined in order, so the result is the same for any thread count.
/// No byte a point is kept: each thread fills blocks of 1M indices (on huge pages, never
/// moved as they fill), copied once into the result.
template <typename Bits>
std::vector<std::vector<std::uint32_t>> selectByBits(std::size_t n, std::size_t lists, int threads,
                                                     const Bits& bits) {
  constexpr std::size_t kBlock = std::size_t{1} << 20;
  using Blocks = std::vector<std::vector<std::uint32_t>>;
  const int nt = threadsFor(n, kParallelMinCheap, threads);
  std::vector<std::vector<Blocks>> parts(static_cast<std::size_t>(nt), std::vector<Blocks>(lists));
  forEachRange(n, nt, [&](int t, std::size_t begin, std::size_t end) {
    auto& part = parts[static_cast<std::size_t>(t)];
    for (std::size_t i = begin; i < end; ++i) {
      for (unsigned b = bits(i); b != 0; b &= b - 1) {
        Blocks& blocks = part[static_cast<std::size_t>(std::countr_zero(b))];
        if (blocks.empty() || blocks.back().size() == kBlock)
          reserveHuge(blocks.emplace_back(), kBlock);
        blocks.back().push_back(static_cast<std::uint32_t>(i));
      }
    }
  });
  std::vector<std::vector<std::uint32_t>> out(lists);
  for (std::size_t l = 0; l < lists; ++l) {
    std::size_t total = 0;
    for (const auto& part : parts)
      for (const auto& block : part[l]) total += block.size();
    reserveHuge(out[l], total);
    for (auto& part : parts) {
      for (const auto& block : part[l]) out[l].insert(out[l].end(), block.begin(), block.end());
      part[l] = {};
    }
  }
  return out;
}

/// Face points with fewer than min_neighbours others within radius_mm in the face plane are
/// isolated: outliers crossing the slab. Returns the others, in their order.
[[nodiscard]] std::vector<std::uint32_t> connectedOnGrid(const Cloud& cloud,
                                                         const std::vector<std::uint32_t>& on_face,
                                                         const Eigen::Vector3d& normal,
                                                         double radius_mm,
                                                         std::size_t min_neighbours);

}  // namespace towerscan::engine::faces_detail
