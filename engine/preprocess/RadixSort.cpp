// Stable LSD radix sort; see RadixSort.h.
#include "engine/preprocess/RadixSort.h"

#include "engine/core/Error.h"
#include "engine/spatial/Parallel.h"

#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace towerscan::engine {

// Stable LSD radix sort on keys ≤ max_key, 11-bit digits, each pass parallel over
// contiguous chunks (per-thread histograms keep it stable). Passes whose digit is the
// same for every key are skipped.
void radixSortByKey(std::vector<KeyIndex>& a, std::uint64_t max_key, int threads_in) {
  const int threads = threadsFor(a.size(), kParallelMinCheap, threads_in);
  constexpr int kDigitBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;
  const int bits = 64 - std::countl_zero(max_key);
  const std::size_t n = a.size();
  std::vector<KeyIndex> tmp(n);
  std::vector<std::size_t> hist(static_cast<std::size_t>(threads) * kBuckets);
  for (int shift = 0; shift < bits; shift += kDigitBits) {
    std::fill(hist.begin(), hist.end(), 0);
    bool skip = false;
#pragma omp parallel num_threads(threads)
    {
      const auto nt = static_cast<std::size_t>(omp_get_num_threads());
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t begin = n * t / nt, end = n * (t + 1) / nt;
      std::size_t* h = hist.data() + t * kBuckets;
      for (std::size_t i = begin; i < end; ++i) ++h[(a[i].key >> shift) & (kBuckets - 1)];
#pragma omp barrier
#pragma omp single
      {
        std::size_t sum = 0;
        for (std::size_t d = 0; d < kBuckets; ++d) {
          std::size_t in_digit = 0;
          for (std::size_t tt = 0; tt < nt; ++tt) {
            const std::size_t c = hist[tt * kBuckets + d];
            hist[tt * kBuckets + d] = sum;
            sum += c;
            in_digit += c;
          }
          if (in_digit == n) skip = true;
        }
      }
      if (!skip)
        for (std::size_t i = begin; i < end; ++i)
          tmp[h[(a[i].key >> shift) & (kBuckets - 1)]++] = a[i];
    }
    if (!skip) a.swap(tmp);
  }
}

std::vector<std::uint32_t> spatialOrder(std::span<const LocalPoint> points, double cell_mm,
                                        int threads) {
  if (!(cell_mm > 0.0) || !std::isfinite(cell_mm))
    throw Error("preprocess", "spatial order needs a positive cell size");
  if (points.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error("preprocess", "more than 2^32 points");
  if (points.empty()) return {};
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const auto& p : points) {
    if (!p.allFinite()) throw Error("preprocess", "non-finite coordinates");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d cells = ((hi - lo).cast<double>() / cell_mm).array().floor() + 1.0;
  if (cells.prod() > 0x1p62) throw Error("preprocess", "spatial order grid exceeds 2^62 cells");
  const auto nx = static_cast<std::uint64_t>(cells.x());
  const auto ny = static_cast<std::uint64_t>(cells.y());
  const double inv = 1.0 / cell_mm;
  std::vector<KeyIndex> pairs(points.size());
  const auto n = static_cast<std::ptrdiff_t>(points.size());
#pragma omp parallel for num_threads(threadsFor(points.size(), kParallelMinCheap, threads)) \
    schedule(static)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const Eigen::Vector3d c = ((points[i] - lo).cast<double>() * inv).array().floor();
    const auto cx = std::min(static_cast<std::uint64_t>(c.x()), nx - 1);
    const auto cy = std::min(static_cast<std::uint64_t>(c.y()), ny - 1);
    const auto cz = static_cast<std::uint64_t>(c.z());
    pairs[i] = {cx + nx * (cy + ny * cz), static_cast<std::uint32_t>(i)};
  }
  radixSortByKey(pairs, static_cast<std::uint64_t>(cells.prod()) - 1, threads);
  std::vector<std::uint32_t> order(points.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) order[i] = pairs[i].index;
  return order;
}

}  // namespace towerscan::engine
