#pragma once
/// Reads Leica PTX, one or more stations.

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// See readScan for the contract; throws Error("io.ptx", ...) for a bad file.
[[nodiscard]] ScanData readPtx(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
