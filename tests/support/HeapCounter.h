#pragma once
/// Live and peak bytes of the test process's operator new (engine_tests replaces the global
/// operator new and delete with counting ones): measures what a stage allocates without
/// timing anything. Counts usable sizes, so equal inputs give equal figures.

#include <cstddef>

namespace towerscan::testing {

/// False in sanitizer builds, whose allocators the counter must not replace.
[[nodiscard]] bool heapCounterActive();
/// Bytes allocated through operator new and not yet freed.
[[nodiscard]] std::size_t liveHeapBytes();
/// The largest liveHeapBytes() since the last resetPeakHeapBytes().
[[nodiscard]] std::size_t peakHeapBytes();
/// Starts a new peak at the bytes live now.
void resetPeakHeapBytes();

}  // namespace towerscan::testing
