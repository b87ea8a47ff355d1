// ASPRS LAS 1.0-1.4 reader, hand-written: Debian 12 packages no LAS library (apt-cache search
// finds no liblas, PDAL or LASzip package), and a LAS point is simply three int32 at the
// start of each record: X = x_raw * scale + offset (LAS 1.4 R15, section 2.4 and table 4).
#include "engine/io/LasReader.h"

#include "engine/core/Stopwatch.h"
#include "engine/io/MappedFile.h"
#include "engine/io/ReadSupport.h"

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace towerscan::engine {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the LAS reader assumes a little-endian host");

constexpr ScanFormat kLas = ScanFormat::Las;
constexpr std::size_t kReleaseEvery = std::size_t{1} << 20;  // points between page releases
constexpr std::size_t kMinHeaderBytes = 227;                 // the LAS 1.0-1.2 header
constexpr std::size_t kLas14HeaderBytes = 375;

/// Minimum record length of point formats 0-10 (LAS 1.4 R15, tables 7-17).
constexpr std::array<std::size_t, 11> kRecordBytes = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

template <typename T>
T at(std::string_view data, std::size_t offset) {
  T value;
  std::memcpy(&value, data.data() + offset, sizeof value);
  return value;
}

}  // namespace

ScanData readLas(const std::filesystem::path& path, const ReadParams& params) {
  const Stopwatch stopwatch;
  io_detail::MappedFile file(path, "io.las");
  const std::string_view data = file.view();
  if (data.size() < kMinHeaderBytes || data.substr(0, 4) != "LASF") {
    throw io_detail::readError(path, kLas,
                               "not a LAS file (no \"LASF\" signature and full header)");
  }
  const auto format_byte = at<std::uint8_t>(data, 104);
  if ((format_byte & 0xC0U) != 0) {
    throw io_detail::readError(path, ScanFormat::Laz, "LAZ is compressed; decompress it first",
                               ErrorKind::Unsupported);
  }
  const auto major = at<std::uint8_t>(data, 24);
  const auto minor = at<std::uint8_t>(data, 25);
  const std::string version = std::to_string(major) + "." + std::to_string(minor);
  if (major != 1 || minor > 4) {
    throw io_detail::readError(path, kLas, "LAS version " + version + " is not supported",
                               ErrorKind::Unsupported);
  }
  const auto header_bytes = at<std::uint16_t>(data, 94);
  const auto point_offset = at<std::uint32_t>(data, 96);
  const auto record_bytes = at<std::uint16_t>(data, 105);
  const unsigned point_format = format_byte;
  if (point_format >= kRecordBytes.size()) {
    throw io_detail::readError(path, kLas,
                               "point format " + std::to_string(point_format) + " is not supported",
                               ErrorKind::Unsupported);
  }
  if (record_bytes < kRecordBytes[point_format]) {
    throw io_detail::readError(path, kLas,
                               "point records of " + std::to_string(record_bytes) +
                                   " bytes are too short for point format " +
                                   std::to_string(point_format));
  }
  if (header_bytes < kMinHeaderBytes || point_offset < header_bytes || point_offset > data.size()) {
    throw io_detail::readError(path, kLas,
                               "inconsistent header: header size " + std::to_string(header_bytes) +
                                   ", points at byte " + std::to_string(point_offset) +
                                   ", file size " + std::to_string(data.size()));
  }
  std::uint64_t count = at<std::uint32_t>(data, 107);
  if (minor >= 4 && header_bytes >= kLas14HeaderBytes && data.size() >= kLas14HeaderBytes) {
    // LAS 1.4 keeps the legacy 32-bit count at 0 for large files.
    const auto count64 = at<std::uint64_t>(data, 247);
    if (count64 != 0) count = count64;
  }
  const Eigen::Vector3d scale(at<double>(data, 131), at<double>(data, 139), at<double>(data, 147));
  const Eigen::Vector3d offset(at<double>(data, 155), at<double>(data, 163), at<double>(data, 171));
  const Eigen::Vector3d hi(at<double>(data, 179), at<double>(data, 195), at<double>(data, 211));
  const Eigen::Vector3d lo(at<double>(data, 187), at<double>(data, 203), at<double>(data, 219));
  if (!scale.allFinite() || !offset.allFinite() || (scale.array() == 0.0).any()) {
    throw io_detail::readError(path, kLas, "invalid scale or offset in the header");
  }
  if (count == 0) throw io_detail::readError(path, kLas, "the header declares 0 points");
  const std::size_t left = data.size() - point_offset;
  if (count > left / record_bytes) {
    throw io_detail::readError(path, kLas,
                               "truncated data: the header declares " + std::to_string(count) +
                                   " points of " + std::to_string(record_bytes) +
                                   " bytes from byte " + std::to_string(point_offset) +
                                   ", but only " + std::to_string(left) + " bytes follow");
  }

  io_detail::CloudBuilder builder(params.units.value_or(Units::Millimetres), &params.progress);
  const auto rawPoint = [&](std::size_t i) {
    std::array<std::int32_t, 3> raw{};
    std::memcpy(raw.data(), data.data() + point_offset + i * record_bytes, sizeof raw);
    return Eigen::Vector3d(raw[0] * scale.x() + offset.x(), raw[1] * scale.y() + offset.y(),
                           raw[2] * scale.z() + offset.z());
  };
  // The header's bounds centre makes a good origin, unless the bounds are stale.
  const Eigen::Vector3d first = rawPoint(0);
  if (lo.allFinite() && hi.allFinite() && (lo.array() - 1.0 <= first.array()).all() &&
      (first.array() <= hi.array() + 1.0).all()) {
    builder.originHint(lo, hi);
  }
  builder.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const Eigen::Vector3d p = rawPoint(i);
    builder.add(p.x(), p.y(), p.z());
    if (i % kReleaseEvery == kReleaseEvery - 1) file.releaseBefore(point_offset + i * record_bytes);
  }
  ScanData result = builder.finish(path, kLas, count);
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
