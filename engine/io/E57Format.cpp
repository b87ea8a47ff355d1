#include "engine/io/E57Format.h"

#include <array>
#include <cstring>

#if defined(__x86_64__)
#include <nmmintrin.h>
#endif

namespace towerscan::engine::e57_detail {
namespace {

constexpr std::uint32_t kCastagnoli = 0x82F63B78U;  // reflected polynomial

constexpr std::array<std::uint32_t, 256> makeTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i;
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 1U) != 0 ? (crc >> 1) ^ kCastagnoli : crc >> 1;
    table[i] = crc;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kTable = makeTable();

std::uint32_t crc32cTable(const unsigned char* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < size; ++i) crc = kTable[(crc ^ data[i]) & 0xFFU] ^ (crc >> 8);
  return ~crc;
}

#if defined(__x86_64__)
// SSE4.2 has the Castagnoli CRC as an instruction: about 10x the table's speed.
__attribute__((target("sse4.2"))) std::uint32_t crc32cSse42(const unsigned char* data,
                                                            std::size_t size) {
  std::uint64_t crc = 0xFFFFFFFFU;
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    std::uint64_t word = 0;
    std::memcpy(&word, data + i, sizeof word);
    crc = _mm_crc32_u64(crc, word);
  }
  auto crc32 = static_cast<std::uint32_t>(crc);
  for (; i < size; ++i) crc32 = _mm_crc32_u8(crc32, data[i]);
  return ~crc32;
}
#endif

}  // namespace

std::uint32_t crc32c(const unsigned char* data, std::size_t size) {
#if defined(__x86_64__)
  static const bool kHardware = __builtin_cpu_supports("sse4.2") != 0;
  if (kHardware) return crc32cSse42(data, size);
#endif
  return crc32cTable(data, size);
}

}  // namespace towerscan::engine::e57_detail
