#pragma once
/// The JSON of `towerscan info --json` (and of a stored scan's summary): format, finite
/// points, bounding box in mm, stations and warnings.

#include "engine/io/ScanReader.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

/// {"format": "pcd", "points": N, "bbox_mm": {"min": [x,y,z], "max": [x,y,z]}, "stations": K,
///  "warnings": [...], "header_points": H, "dropped_nonfinite": D, "read_ms": T}.
/// Bounds are in the scan frame, rounded to 0.001 mm.
[[nodiscard]] nlohmann::json scanInfoJson(const engine::ScanData& data);

}  // namespace towerscan::api
