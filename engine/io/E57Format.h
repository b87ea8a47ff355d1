#pragma once
/// Layout constants and checksums shared by the E57 reader and writer (internal to engine/io).

#include <cstddef>
#include <cstdint>

namespace towerscan::engine::e57_detail {

/// ASTM E2807 section 8: the file is a sequence of 1024-byte pages, each ending in the
/// CRC-32C (big-endian) of its first 1020 bytes; offsets inside binary sections are logical
/// (checksums left out), offsets in the XML and the file header are physical.
constexpr std::uint64_t kPageBytes = 1024;
constexpr std::uint64_t kPageDataBytes = 1020;
constexpr std::size_t kFileHeaderBytes = 48;
constexpr std::size_t kSectionHeaderBytes = 32;
constexpr std::size_t kDataPacketHeaderBytes = 6;
/// The standard caps a packet at 64 KiB (its length field is 16 bits).
constexpr std::size_t kMaxPacketBytes = 65536;

[[nodiscard]] constexpr std::uint64_t logicalToPhysical(std::uint64_t logical) {
  return logical / kPageDataBytes * kPageBytes + logical % kPageDataBytes;
}
[[nodiscard]] constexpr std::uint64_t physicalToLogical(std::uint64_t physical) {
  return physical / kPageBytes * kPageDataBytes + physical % kPageBytes;
}

/// Bits of a bit-packed Integer or ScaledInteger field holding [minimum, maximum]:
/// ceil(log2(maximum - minimum + 1)).
[[nodiscard]] constexpr unsigned integerBits(std::int64_t minimum, std::int64_t maximum) {
  const std::uint64_t range =
      static_cast<std::uint64_t>(maximum) - static_cast<std::uint64_t>(minimum);
  unsigned bits = 0;
  while (bits < 64 && (range >> bits) != 0) ++bits;
  return bits;
}

/// CRC-32C (Castagnoli) of `size` bytes, as E57 pages carry it.
[[nodiscard]] std::uint32_t crc32c(const unsigned char* data, std::size_t size);

}  // namespace towerscan::engine::e57_detail
