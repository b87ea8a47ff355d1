#pragma once
/// Reads ASTM E2807 (E57) files: every data3D scan, its pose applied.

#include "engine/io/ScanReader.h"

namespace towerscan::engine {

/// See readScan for the contract; throws Error("io.e57", ...) for a bad file (bad page
/// CRC-32C, truncated file, bad XML, wrong signature, packets that disagree with the
/// prototype), ErrorKind::Unsupported for valid features we do not decode (String fields,
/// codecs other than bit-packing).
/// E57 coordinates are metres by definition, so params.units is ignored: the cloud is
/// always metres converted to millimetres. Points whose invalid-state field says
/// "direction only" (1) or "invalid" (2) are skipped and counted in a warning. Each scan's
/// pose (quaternion w x y z, translation) maps its points into the file's frame;
/// stations = number of data3D scans, Cloud::station filled when there are several;
/// station_origins_mm = each pose's translation (the origin when a scan has no pose).
/// images2D are not read.
[[nodiscard]] ScanData readE57(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
