#include "engine/io/PlyWriter.h"

#include "engine/io/OutputFile.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

namespace towerscan::engine {
namespace {

bool needsDouble(const Cloud& cloud) {
  const Bounds bounds = boundsOf(cloud);
  const double reach =
      std::max(bounds.min_mm.cwiseAbs().maxCoeff(), bounds.max_mm.cwiseAbs().maxCoeff());
  return reach > kPlyFloatLimitMm;
}

template <typename T>
void appendBinary(std::string& out, T value, bool swap) {
  if constexpr (sizeof(T) == 4) {
    auto bits = std::bit_cast<std::uint32_t>(value);
    if (swap) bits = __builtin_bswap32(bits);
    out.append(reinterpret_cast<const char*>(&bits), sizeof bits);
  } else {
    auto bits = std::bit_cast<std::uint64_t>(value);
    if (swap) bits = __builtin_bswap64(bits);
    out.append(reinterpret_cast<const char*>(&bits), sizeof bits);
  }
}

template <typename T>
void writeBinaryPoints(io_detail::OutputFile& out, const Cloud& cloud, bool swap) {
  constexpr std::size_t kBatch = 1 << 16;
  std::string batch;
  batch.reserve(kBatch * 3 * sizeof(T));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.world(i);
    for (int axis = 0; axis < 3; ++axis) appendBinary(batch, static_cast<T>(p[axis]), swap);
    if (batch.size() >= kBatch * 3 * sizeof(T)) {
      out.write(batch);
      batch.clear();
    }
  }
  out.write(batch);
}

}  // namespace

void writePly(const std::filesystem::path& path, const Cloud& cloud, const PlyWriteParams& params) {
  const bool use_double = params.double_precision || needsDouble(cloud);
  io_detail::OutputFile out(path, "io.ply");
  std::string header = "ply\nformat ";
  switch (params.encoding) {
    case PlyEncoding::BinaryLittleEndian:
      header += "binary_little_endian 1.0\n";
      break;
    case PlyEncoding::BinaryBigEndian:
      header += "binary_big_endian 1.0\n";
      break;
    case PlyEncoding::Ascii:
      header += "ascii 1.0\n";
      break;
  }
  header += "comment towerscan, millimetres, scan frame\n";
  header += "element vertex " + std::to_string(cloud.size()) + "\n";
  const char* type = use_double ? "double" : "float";
  for (const char* axis : {"x", "y", "z"})
    header += std::string("property ") + type + " " + axis + "\n";
  header += "end_header\n";
  out.write(header);

  if (params.encoding == PlyEncoding::Ascii) {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d p = cloud.world(i);
      for (int axis = 0; axis < 3; ++axis) {
        if (axis > 0) out.write(" ");
        if (use_double) {
          out.writeNumber(p[axis]);
        } else {
          out.writeNumber(static_cast<float>(p[axis]));
        }
      }
      out.write("\n");
    }
  } else {
    const bool swap = (params.encoding == PlyEncoding::BinaryBigEndian) ==
                      (std::endian::native == std::endian::little);
    if (use_double) {
      writeBinaryPoints<double>(out, cloud, swap);
    } else {
      writeBinaryPoints<float>(out, cloud, swap);
    }
  }
  out.close();
}

}  // namespace towerscan::engine
