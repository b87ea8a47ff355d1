#pragma once
/// Transparent huge pages for large scratch buffers: a 2 MB page costs one page fault where
/// 4 KB pages cost 512. On the shared VM measured, a fault costs about 4 µs, and the faults
/// of a 20M-point pair's buffers took a quarter of its CPU time. Only a hint: without THP
/// (or under 4 MB) nothing changes.

#include <cstddef>
#include <vector>

namespace towerscan::engine {

/// Advises huge pages for the whole 2 MB pages inside [data, data + bytes), when bytes is at
/// least 4 MB. Call it before the pages are first written: pages already touched stay small.
void adviseHugePages(const void* data, std::size_t bytes);

/// v.reserve(n) with the reserved room advised huge; what is reserved but never written costs
/// no memory.
template <typename T>
void reserveHuge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(T));
}

/// n copies of `value`, on huge pages.
template <typename T>
std::vector<T> hugeVector(std::size_t n, const T& value = T{}) {
  std::vector<T> v;
  reserveHuge(v, n);
  v.assign(n, value);
  return v;
}

}  // namespace towerscan::engine
