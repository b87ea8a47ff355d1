#pragma once
/// The end-face plane's warp (EndFaces.cpp, fitFacePlane): the face fitted as its plane plus a
/// quadratic, so that its plane's normal does not lean towards where the stations sampled it.

#include "engine/core/Cloud.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace towerscan::engine::faces_detail {

/// A face as h = q(u, v) along a plane's normal, q quadratic in the plane coordinates (m) from
/// the centre of the points' extent: the plane's tilt plus the face's warp (twist, bowl).
struct FaceSurface {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // local frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(), eu, ev;
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();

  [[nodiscard]] Eigen::Matrix<double, 6, 1> terms(const Eigen::Vector3d& d) const {
    const double u = 1e-3 * d.dot(eu), v = 1e-3 * d.dot(ev);
    return (Eigen::Matrix<double, 6, 1>() << 1.0, u, v, u * u, u * v, v * v).finished();
  }
  // The tangent plane's normal at the centre.
  [[nodiscard]] Eigen::Vector3d tangentNormal() const {
    return (normal - 1e-3 * (q(1) * eu + q(2) * ev)).normalized();
  }
};

/// The station density varies several-fold across a face, so a plane alone fitted to a warped
/// face tilts towards its densely sampled side (up to 20 µrad on the synthetic tower's 0.5 mm
/// twists). With the warp's even terms fitted beside it, the slopes at the centre of a centrally
/// symmetric face are the plane an evenly sampled face gives. Where the warp terms would make
/// a slope's variance more than 4 times a plane's (a strip, a corner), only the plane is
/// fitted, and likewise where the warp does not lower the residual beyond chance. `use` indexes pts
/// and weight; centre and normal in the points' local frame.
[[nodiscard]] FaceSurface fitFaceSurface(const std::vector<LocalPoint>& pts,
                                         const std::vector<double>& weight,
                                         const std::vector<std::size_t>& use,
                                         const Eigen::Vector3d& normal,
                                         const Eigen::Vector3d& centre);

/// The centre of the points' extent (0.1 % to 99.9 % quantiles) on the plane across `normal`.
[[nodiscard]] Eigen::Vector3d extentCentre(const std::vector<LocalPoint>& pts,
                                           const std::vector<std::size_t>& use,
                                           const Eigen::Vector3d& normal);

}  // namespace towerscan::engine::faces_detail
