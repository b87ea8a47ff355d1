#pragma once
/// Reads XYZ, PTS and CSV text: x y z first on each line, further columns ignored.

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// Fields are separated by blanks, tabs, commas or semicolons. An optional first line that is
/// not numeric is a header; a first line holding one integer is a PTS point count and must
/// match the data. `as` is the format reported (and named in errors): Xyz, Pts or Csv.
/// Throws Error("io.<as>", ...) for a bad file.
[[nodiscard]] ScanData readText(const std::filesystem::path& path, const ReadParams& params = {},
                                ScanFormat as = ScanFormat::Xyz);

}  // namespace towerscan::engine
