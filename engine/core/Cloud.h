#pragma once
/// The one point-cloud type of the engine.

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace towerscan::engine {

/// A point stored as float millimetres relative to the cloud's local origin.
using LocalPoint = Eigen::Vector3f;

/// A point cloud in millimetres. Scan coordinates can be 1e6–1e7 mm from the
/// origin, so each point is stored as float around `origin_mm` (double):
/// a segment spans tens of metres, where float still resolves 0.002 mm.
/// Every coordinate a stage reports is in the scan frame: `origin_mm + point`.
/// Not thread-safe for writing; concurrent reads are fine.
struct Cloud {
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();
  std::vector<LocalPoint> points;
  /// Station index per point; empty when the scan has a single station.
  std::vector<std::uint16_t> station;

  [[nodiscard]] std::size_t size() const { return points.size(); }
  [[nodiscard]] bool empty() const { return points.empty(); }
  [[nodiscard]] Eigen::Vector3d world(std::size_t i) const {
    return origin_mm + points[i].cast<double>();
  }
  [[nodiscard]] Eigen::Vector3d world(const LocalPoint& p) const {
    return origin_mm + p.cast<double>();
  }
  [[nodiscard]] LocalPoint local(const Eigen::Vector3d& world_mm) const {
    return (world_mm - origin_mm).cast<float>();
  }
};

/// Axis-aligned bounds in the scan frame, millimetres.
struct Bounds {
  Eigen::Vector3d min_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_mm = Eigen::Vector3d::Zero();
  [[nodiscard]] Eigen::Vector3d extent_mm() const { return max_mm - min_mm; }
};

/// Bounds of a non-empty cloud in the scan frame; zero bounds for an empty one.
[[nodiscard]] Bounds boundsOf(const Cloud& cloud);

/// A new cloud holding the points at `indices`, sharing the origin (and stations, if any).
[[nodiscard]] Cloud selectPoints(const Cloud& cloud, const std::vector<std::uint32_t>& indices);

/// Returns the resident pages of the cloud's unused capacity (after points were removed in
/// place) to the system without moving the points, as shrink_to_fit would by copying them.
void releaseSpareCapacity(Cloud& cloud);

}  // namespace towerscan::engine
