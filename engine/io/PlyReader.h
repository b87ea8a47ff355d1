#pragma once
/// Reads PLY (ascii, binary little or big endian).

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// See readScan for the contract; throws Error("io.ply", ...) for a bad file.
[[nodiscard]] ScanData readPly(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
