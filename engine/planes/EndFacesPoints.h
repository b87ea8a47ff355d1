#pragma once
/// The end-face stage's linear passes over the whole cloud (EndFaces.cpp): the points a test
/// selects, marked in parallel and listed in index order, and the face points' isolation test;
/// and the even thinning of a list before a fit.

#include "engine/core/Cloud.h"
#include "engine/core/HugePages.h"
#include "engine/spatial/Parallel.h"

#include <Eigen/Core>

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

namespace towerscan::engine::faces_detail {

/// Every (size / limit)-th of `indices`, at most `limit` of them, in order.
[[nodiscard]] std::vector<std::uint32_t> thinEvenly(const std::vector<std::uint32_t>& indices,
                                                    std::size_t limit);

/// body(t, begin, end) for the t-th of `ranges` contiguous ranges of [0, n), one thread each;
/// every range but the last starts and ends on a multiple of 64.
void forEachRange(std::size_t n, int ranges,
                  const std::function<void(int, std::size_t, std::size_t)>& body);

/// Up to eight tests over the points, one byte a point (bit l: point i passes test l). One
/// mask serves all of the stage's passes, so its pages are touched once, and a list is made
/// only for the tests whose points are wanted, at its final size: no per-point storage
/// beyond the byte. The lists are in index order, the same for any thread count.
class PointMask {
 public:
  /// Sets the mask to bits(i) for i < n, in parallel.
  template <typename Bits>
  void mark(std::size_t n, int threads, const Bits& bits) {
    if (mask_.size() < n) {
      mask_ = {};
      reserveHuge(mask_, n);
      mask_.resize(n);
    }
    n_ = n;
    ranges_ = threadsFor(n, kParallelMinCheap, threads);
    counts_.assign(static_cast<std::size_t>(ranges_), {});
    forEachRange(n, ranges_, [&](int t, std::size_t begin, std::size_t end) {
      auto& count = counts_[static_cast<std::size_t>(t)];
      for (std::size_t i = begin; i < end; ++i) {
        const auto b = static_cast<std::uint8_t>(bits(i));
        mask_[i] = b;
        for (unsigned m = b; m != 0; m &= m - 1)
          ++count[static_cast<std::size_t>(std::countr_zero(m))];
      }
    });
  }
  /// Points passing test l in the last mark.
  [[nodiscard]] std::size_t count(unsigned l) const;
  /// The points passing test l, ascending; more than `limit` of them are thinned evenly (the
  /// k-th of `limit` is the (k · count / limit)-th point).
  [[nodiscard]] std::vector<std::uint32_t> select(
      unsigned l, std::size_t limit = std::numeric_limits<std::size_t>::max()) const;

 private:
  std::vector<std::uint8_t> mask_;
  std::size_t n_ = 0;
  int ranges_ = 1;
  std::vector<std::array<std::size_t, 8>> counts_;
};

/// Drops from on_face (kept in order) the face points with fewer than min_neighbours others
/// within radius_mm in the face plane: outliers crossing the slab. Returns the sum of the
/// points kept (local frame, in their order), for their centroid.
[[nodiscard]] Eigen::Vector3d dropIsolated(const Cloud& cloud, std::vector<std::uint32_t>& on_face,
                                           const Eigen::Vector3d& normal, double radius_mm,
                                           std::size_t min_neighbours);

}  // namespace towerscan::engine::faces_detail
