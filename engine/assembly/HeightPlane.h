#pragma once
/// The least-squares height plane shared by the seating's support facet and the faces' flatness.

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

namespace towerscan::engine {

/// Least-squares plane z = a·x + b·y + c through the points; returns (a, b, c). At least
/// three points not on one line.
[[nodiscard]] inline Eigen::Vector3d fitHeightPlane(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    a += row * row.transpose();
    b += row * p.z();
  }
  return a.ldlt().solve(b);
}

}  // namespace towerscan::engine
