#pragma once
/// Writes a cloud as XYZ text: one "x y z" line per point, scan frame.

#include "engine/core/Cloud.h"
#include "engine/io/Units.h"

#include <filesystem>

namespace towerscan::engine {

struct XyzWriteParams {
  /// Units of the written numbers (the cloud is in mm).
  Units units = Units::Millimetres;
  /// Digits after the decimal point; 3 in mm (micrometres).
  int decimals = 3;
  /// ' ' for XYZ, ',' for CSV.
  char separator = ' ';
  /// Writes an "x y z" header line first.
  bool header = false;
};

/// Throws Error("io.xyz", ...) if the file cannot be written.
void writeXyz(const std::filesystem::path& path, const Cloud& cloud,
              const XyzWriteParams& params = {});

}  // namespace towerscan::engine
