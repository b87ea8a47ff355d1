#pragma once
/// Writes ASTM E2807 (E57) files: one data3D scan per station, bit-packed, with its pose.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace towerscan::engine {

/// One data3D scan of an E57 file.
struct E57Scan {
  /// Points in the scan's own frame, metres (E57's unit).
  std::vector<Eigen::Vector3d> points_m;
  /// Empty, or one per point: 0 valid, 1 direction only, 2 invalid (readers skip 1 and 2).
  std::vector<std::uint8_t> invalid_state;
  /// Scan frame to file frame: p_file = rotation * p_scan + translation_m.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
};

/// How the coordinates are stored.
enum class E57Coordinates { FloatDouble, FloatSingle, ScaledInteger, Spherical };

struct E57WriteParams {
  /// Cartesian double, single or scaled-integer fields, or spherical (double) ones.
  E57Coordinates coordinates = E57Coordinates::ScaledInteger;
  /// Step of ScaledInteger coordinates, metres (0.1 mm).
  double scale_m = 1e-4;
  /// Records per data packet at most (fewer if a packet would pass 64 KiB).
  std::size_t packet_records = 4096;
  /// Also writes a 10-bit intensity field (0..1023, the point index modulo 1024).
  bool intensity = true;
};

/// Writes `scans` to `path`. Throws Error("io.e57", ...) for no scans, a NaN or Inf point, an
/// invalid_state of the wrong size, packet_records 0, a non-positive scale, or a write failure.
void writeE57(const std::filesystem::path& path, const std::vector<E57Scan>& scans,
              const E57WriteParams& params = {});

}  // namespace towerscan::engine
