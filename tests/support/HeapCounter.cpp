// Counting replacements of the global operator new and delete (see HeapCounter.h). Every
// form of new and delete funnels into countedAlloc and countedFree, which track the
// usable size glibc reports; the aligned forms use aligned_alloc, which free() releases.
#include "tests/support/HeapCounter.h"

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TOWERSCAN_HEAP_COUNTER 0
#else
#define TOWERSCAN_HEAP_COUNTER 1
#endif

namespace towerscan::testing {
namespace {

std::atomic<std::size_t> g_live{0};
std::atomic<std::size_t> g_peak{0};

[[maybe_unused]] void* countedAlloc(std::size_t size, std::size_t alignment) {
  void* p = alignment <= alignof(std::max_align_t)
                ? std::malloc(size == 0 ? 1 : size)
                : std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
  if (p == nullptr) return nullptr;
  const std::size_t live = g_live.fetch_add(malloc_usable_size(p)) + malloc_usable_size(p);
  std::size_t peak = g_peak.load();
  while (live > peak && !g_peak.compare_exchange_weak(peak, live)) {
  }
  return p;
}

[[maybe_unused]] void countedFree(void* p) {
  if (p == nullptr) return;
  g_live.fetch_sub(malloc_usable_size(p));
  std::free(p);
}

}  // namespace

bool heapCounterActive() {
  return TOWERSCAN_HEAP_COUNTER != 0;
}
std::size_t liveHeapBytes() {
  return g_live.load();
}
std::size_t peakHeapBytes() {
  return g_peak.load();
}
void resetPeakHeapBytes() {
  g_peak.store(g_live.load());
}

}  // namespace towerscan::testing

#if TOWERSCAN_HEAP_COUNTER
namespace {

void* allocOrThrow(std::size_t size, std::size_t alignment) {
  void* p = towerscan::testing::countedAlloc(size, alignment);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace

void* operator new(std::size_t size) {
  return allocOrThrow(size, 0);
}
void* operator new[](std::size_t size) {
  return allocOrThrow(size, 0);
}
void* operator new(std::size_t size, std::align_val_t a) {
  return allocOrThrow(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return allocOrThrow(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return towerscan::testing::countedAlloc(size, 0);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return towerscan::testing::countedAlloc(size, 0);
}
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return towerscan::testing::countedAlloc(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return towerscan::testing::countedAlloc(size, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete[](void* p) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete(void* p, std::size_t) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  towerscan::testing::countedFree(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  towerscan::testing::countedFree(p);
}
#endif
