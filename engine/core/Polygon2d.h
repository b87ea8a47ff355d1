#pragma once
/// 2-D polygon helpers in a plan frame (mm); insideConvex, signedArea and perimeter sit
/// next to Ring in engine/core/Geometry.h.

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace towerscan::engine {

/// Twice the signed area of triangle (o, a, b): positive when o → a → b turns left.
[[nodiscard]] inline double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                                  const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

/// The convex hull, counter-clockwise from the lowest-x (then lowest-y) point, without
/// collinear points (Andrew's monotone chain); empty when fewer than 3 points or all of
/// them on one line.
[[nodiscard]] inline std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> p) {
  if (p.size() < 3) return {};
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h.size() >= 3 ? h : std::vector<Eigen::Vector2d>{};
}

}  // namespace towerscan::engine
