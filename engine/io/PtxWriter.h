#pragma once
/// Writes Leica PTX (ASCII, one or more stations).

#include "engine/core/Cloud.h"
#include "engine/io/Units.h"

#include <Eigen/Geometry>

#include <filesystem>
#include <vector>

namespace towerscan::engine {

/// One scanner station of a PTX file.
struct PtxStation {
  /// Points in the station's own frame (scanner at 0), millimetres.
  Cloud cloud;
  /// Station frame to the common frame: p_common = station_to_common * p_station
  /// (column-vector convention here; the file stores its transpose, translation in the last row).
  Eigen::Isometry3d station_to_common = Eigen::Isometry3d::Identity();
  /// Scan grid; columns × rows must be at least cloud.size(), the rest of the grid is
  /// written as "0 0 0" (no return). 0 × 0 writes one column holding all points.
  int columns = 0;
  int rows = 0;
};

/// Writes `stations` in order, coordinates in `units` (x y z intensity per point; intensity 0.5).
/// Throws Error("io.ptx", ...) on an empty station list, a grid too small for its
/// points, or a write failure.
void writePtx(const std::filesystem::path& path, const std::vector<PtxStation>& stations,
              Units units = Units::Metres);

}  // namespace towerscan::engine
