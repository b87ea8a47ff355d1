#pragma once
/// How many threads a parallel loop over `items` should use: an OpenMP team pays off only
/// when the loop's work outweighs its barrier. On a loaded machine a team of two waits at
/// every barrier for whichever thread the scheduler has parked (measured: a 1M-point pair
/// took 3.9 s wall with 2 threads, 1.1 s with 1, at load 13), so small loops run alone.

#include <cstddef>

namespace towerscan::engine {

/// Loops doing a few arithmetic operations an item (distances to a plane, grid keys).
inline constexpr std::size_t kParallelMinCheap = std::size_t{1} << 21;
/// Loops doing a neighbour query an item.
inline constexpr std::size_t kParallelMinQueries = std::size_t{1} << 14;

[[nodiscard]] inline int threadsFor(std::size_t items, std::size_t min_items, int threads) {
  return items >= min_items && threads > 1 ? threads : 1;
}

}  // namespace towerscan::engine
