#pragma once
/// A stable, parallel LSD radix sort of (64-bit key, point index) pairs: the ordering
/// behind voxel filters and spatially coherent query orders.

#include "engine/core/Cloud.h"

#include <cstdint>
#include <span>
#include <vector>

namespace towerscan::engine {

struct KeyIndex {
  std::uint64_t key = 0;
  std::uint32_t index = 0;
};

/// Sorts by key, stable, for keys ≤ max_key (only the digits max_key needs are sorted).
/// The result does not depend on `threads`.
void radixSortByKey(std::vector<KeyIndex>& pairs, std::uint64_t max_key, int threads);

/// Indices of `points` in the raster order of cubic cells of `cell_mm` (z, then y, then x;
/// stable within a cell): neighbours in space become neighbours in memory, which makes
/// KD-tree queries in that order several times faster. Throws Error("preprocess") on a
/// non-positive cell or non-finite points.
[[nodiscard]] std::vector<std::uint32_t> spatialOrder(std::span<const LocalPoint> points,
                                                      double cell_mm, int threads);

}  // namespace towerscan::engine
