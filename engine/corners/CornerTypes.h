#pragma once
/// Input and result shared by the corner stages.

#include "engine/core/Cloud.h"
#include "engine/core/Geometry.h"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace towerscan::engine {

/// One end face as the corner stages see it.
struct CornerInput {
  FaceFrame frame;
  Plane plane;
  /// Points of the face's outer boundary (outer ring), plan frame, mm.
  std::vector<Eigen::Vector2d> outer_boundary_mm;
  /// The segment's points, for the side walls near the face; may be null (boundary only).
  const Cloud* cloud = nullptr;
  /// Candidate side-wall points of `cloud`; empty means every point is a candidate.
  std::vector<std::uint32_t> wall_indices;
  /// Where the segment's body lies: +1 on the side `plane.normal` points to, −1 on the
  /// other, 0 unknown (both sides are searched). Beyond a face lie supports or the next
  /// segment, whose sides are no part of this face's walls.
  int body_side = 0;
  /// The face's points, plan frame, or null. Given, the line fit takes each side's boundary
  /// line from the outer edge of their band rather than from `outer_boundary_mm`: for a face
  /// seen through the segment's open end, whose boundary points fill the whole plate ring.
  const std::vector<Eigen::Vector2d>* face_points_mm = nullptr;
};

struct CornerResult {
  Corners corners{};
  std::string method;
  /// Support per side (bottom, right, top, left) for line fits: boundary and wall
  /// points; per corner (CornerName order) for the extremum method.
  std::array<std::size_t, 4> side_support{};
  /// RMS residual of the side fits, mm.
  double rms_mm = 0.0;
  std::vector<std::string> warnings;
  /// Points the fits ran on: boundary points and the side-wall candidates read.
  std::size_t points_used = 0;
  double elapsed_ms = 0.0;
};

/// Lifts a plan point onto the face plane (along the frame's z axis), scan frame.
[[nodiscard]] inline Eigen::Vector3d liftToPlane(const FaceFrame& frame, const Plane& plane,
                                                 const Eigen::Vector2d& plan_mm) {
  const Eigen::Vector3d on_frame = frame.toScan(plan_mm);
  const double along = plane.normal.dot(frame.z_axis);
  return on_frame - (plane.signedDistance(on_frame) / along) * frame.z_axis;
}

}  // namespace towerscan::engine
