#pragma once
/// Reads PCD (ascii, binary, binary_compressed), through PCL.

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// See readScan for the contract; throws Error("io.pcd", ...) for a bad file.
[[nodiscard]] ScanData readPcd(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
