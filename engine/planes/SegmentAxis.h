#pragma once
/// The segment axis from the planes of a scan subsample: the direction common to the
/// box's side walls, whichever way the segment stands or lies. Used by EndFaces.

#include "engine/core/Cloud.h"
#include "engine/planes/PlaneSegmentation.h"

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

struct SegmentAxisParams {
  /// A side wall's normal lies within this of perpendicular to the axis, degrees.
  double wall_tilt_deg = 5.0;
  /// The first search keeps to axes within this of world +Z, degrees (scanners level
  /// themselves, so standing segments are found as before); a segment lying on its side
  /// is searched for in every direction only when that axis is closed across (below).
  double max_axis_tilt_deg = 30.0;
  /// A plane across the axis closes it (a plate seen whole) when its points occupy at least
  /// this share of the cells over its extent; end faces are rings and fill far less. Side
  /// walls (seen at grazing angles from low stations) need half of it.
  double min_fill = 0.5;
  /// The segment's up direction in the scan frame, if known; zero: none. Decides which end
  /// of a lying segment is upper; standing segments point up regardless.
  Eigen::Vector3d up_hint = Eigen::Vector3d::Zero();
};

struct SegmentAxis {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit
  /// Planes whose normals are perpendicular to the axis (the side walls among them).
  std::vector<std::size_t> supporters;
  /// The axis lies more than 45° from world Z (the segment lies on its side).
  bool lying = false;
  std::vector<std::string> warnings;
};

/// Planes whose normals lie within `sin_tilt` of perpendicular to `axis`.
[[nodiscard]] std::vector<std::size_t> axisSupporters(const std::vector<DetectedPlane>& planes,
                                                      const Eigen::Vector3d& axis, double sin_tilt);

/// The segment axis of `planes` (found on `sample`). Candidates are cross products of
/// non-parallel plane pairs, weighted by the planes perpendicular to them. An axis is a
/// segment's only if the box is open along it: no filled plane perpendicular to it lies
/// within the side walls' extent (along a wrong axis, two side walls close the box; the
/// end faces of a right one are rings, and the ground lies beyond the walls' footprint).
/// std::nullopt when no two planes fix any axis. Throws Error("faces", …) when every
/// candidate axis is closed across: the scan is no open box such as a segment.
[[nodiscard]] std::optional<SegmentAxis> findSegmentAxis(const std::vector<DetectedPlane>& planes,
                                                         const Cloud& sample,
                                                         const SegmentAxisParams& params);

}  // namespace towerscan::engine
