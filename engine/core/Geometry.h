#pragma once
/// Geometric types shared between stages. All lengths in millimetres; 3-D
/// coordinates in the scan frame (double), 2-D coordinates in a face's plan frame.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

namespace towerscan::engine {

/// An oriented plane: normal · (x − point_mm) = 0.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit length
  Eigen::Vector3d point_mm = Eigen::Vector3d::Zero();  ///< a point on the plane, scan frame
  double rms_mm = 0.0;        ///< RMS distance of the fitted points
  std::size_t inliers = 0;    ///< points that support the plane

  [[nodiscard]] double signedDistance(const Eigen::Vector3d& p_mm) const {
    return normal.dot(p_mm - point_mm);
  }
};

/// A right-handed plan frame on an end face: x along the section's longer side,
/// y across it, z along the segment axis pointing up (from lower to upper face).
struct FaceFrame {
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();  ///< scan frame
  Eigen::Vector3d x_axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d y_axis = Eigen::Vector3d::UnitY();
  Eigen::Vector3d z_axis = Eigen::Vector3d::UnitZ();

  [[nodiscard]] Eigen::Vector2d toPlan(const Eigen::Vector3d& p_mm) const {
    const Eigen::Vector3d d = p_mm - origin_mm;
    return {d.dot(x_axis), d.dot(y_axis)};
  }
  [[nodiscard]] double height(const Eigen::Vector3d& p_mm) const {
    return (p_mm - origin_mm).dot(z_axis);
  }
  [[nodiscard]] Eigen::Vector3d toScan(const Eigen::Vector2d& plan_mm, double height_mm = 0.0) const {
    return origin_mm + plan_mm.x() * x_axis + plan_mm.y() * y_axis + height_mm * z_axis;
  }
};

/// The four outer section corners, named in the face's plan frame.
enum class CornerName : int { BottomLeft = 0, BottomRight = 1, TopRight = 2, TopLeft = 3 };
inline constexpr std::array<CornerName, 4> kCornerNames = {
    CornerName::BottomLeft, CornerName::BottomRight, CornerName::TopRight, CornerName::TopLeft};

[[nodiscard]] constexpr std::string_view cornerLabel(CornerName c) {
  switch (c) {
    case CornerName::BottomLeft: return "bottom_left";
    case CornerName::BottomRight: return "bottom_right";
    case CornerName::TopRight: return "top_right";
    case CornerName::TopLeft: return "top_left";
  }
  return "?";
}

struct Corner {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  ///< scan frame
  Eigen::Vector2d plan_mm = Eigen::Vector2d::Zero();      ///< face plan frame
  double uncertainty_mm = 0.0;  ///< 1-sigma estimate of the position error
};

/// Indexed by CornerName.
using Corners = std::array<Corner, 4>;

/// A closed boundary in a face's plan frame: counter-clockwise when outer,
/// clockwise when it bounds a hole. The last vertex does not repeat the first.
struct Ring {
  std::vector<Eigen::Vector2d> vertices_mm;
  bool is_outer = true;
};

/// Shoelace area, positive for counter-clockwise rings.
[[nodiscard]] inline double signedArea(const Ring& ring) {
  double twice = 0.0;
  const auto& v = ring.vertices_mm;
  for (std::size_t i = 0, n = v.size(); i < n; ++i) {
    const auto& a = v[i];
    const auto& b = v[(i + 1) % n];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

/// Inside or on a counter-clockwise convex polygon; false for an empty one.
[[nodiscard]] inline bool insideConvex(const std::vector<Eigen::Vector2d>& polygon,
                                       const Eigen::Vector2d& q) {
  if (polygon.empty()) return false;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    const Eigen::Vector2d edge = polygon[(i + 1) % n] - polygon[i];
    const Eigen::Vector2d to_q = q - polygon[i];
    if (edge.x() * to_q.y() - edge.y() * to_q.x() < 0.0) return false;
  }
  return true;
}

[[nodiscard]] inline double perimeter(const Ring& ring) {
  double length = 0.0;
  const auto& v = ring.vertices_mm;
  for (std::size_t i = 0, n = v.size(); i < n; ++i) length += (v[(i + 1) % n] - v[i]).norm();
  return length;
}

}  // namespace towerscan::engine
