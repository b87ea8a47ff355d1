#pragma once
/// Order statistics shared by the stages, the benches and the tests: one definition of
/// the median and of the quantile, so every figure that names one means the same rank.

#include <algorithm>
#include <cstddef>
#include <vector>

namespace towerscan::engine {

/// The element of rank ⌊q·(n − 1)⌋ (q in [0, 1]), the lower one where q·(n − 1) falls
/// between two; 0 for no values. Takes a copy: the order of `values` is spent.
template <typename T>
[[nodiscard]] double quantile(std::vector<T> values, double q) {
  if (values.empty()) return 0.0;
  const auto at = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(at), values.end());
  return static_cast<double>(values[at]);
}

/// The element of rank ⌊n / 2⌋: the middle one, the upper of the two middle ones for an
/// even count; 0 for no values.
template <typename T>
[[nodiscard]] double median(std::vector<T> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return static_cast<double>(*mid);
}

}  // namespace towerscan::engine
