#pragma once
/// Writes a cloud as a PLY file with one `vertex` element of x, y, z in millimetres.

#include "engine/core/Cloud.h"

#include <filesystem>

namespace towerscan::engine {

enum class PlyEncoding { BinaryLittleEndian, Ascii, BinaryBigEndian };

struct PlyWriteParams {
  /// binary_little_endian by default: the fastest to read back.
  PlyEncoding encoding = PlyEncoding::BinaryLittleEndian;
  /// true: double x, y, z. false: float x, y, z, except that clouds reaching beyond
  /// kPlyFloatLimitMm from the scan origin are still written as double, because a float
  /// there would round off more than 0.01 mm (PLY has no field for a local origin).
  bool double_precision = false;
};

/// Largest |coordinate| (mm, scan frame) that a float PLY keeps to better than 0.01 mm.
inline constexpr double kPlyFloatLimitMm = 1.0e5;

/// Writes `cloud` in the scan frame (Cloud::world). Throws Error("io.ply", ...) if the
/// file cannot be written.
void writePly(const std::filesystem::path& path, const Cloud& cloud,
              const PlyWriteParams& params = {});

}  // namespace towerscan::engine
