#pragma once
/// Reads Leica PTX, one or more stations.

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// See readScan for the contract; throws Error("io.ptx", ...) for a bad file.
/// station_origins_mm = each station's 4x4 translation, scaled to mm by params.units
/// (metres when none is given, as PTX files are written).
[[nodiscard]] ScanData readPtx(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
