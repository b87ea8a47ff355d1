#pragma once
/// Reads ASPRS LAS 1.0-1.4, point formats 0-10 (LAZ is refused).

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// See readScan for the contract; throws Error("io.las", ...) for a bad file.
[[nodiscard]] ScanData readLas(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
