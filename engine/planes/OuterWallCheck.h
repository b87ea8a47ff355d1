#pragma once
/// The end-face stage's test of a wall taken as outer (EndFaces.cpp's outerWalls): an end
/// face's plate ring reaching beyond it shows it to be an inner plate surface.

#include "engine/core/Cloud.h"
#include "engine/core/Geometry.h"

#include <Eigen/Core>

namespace towerscan::engine::faces_detail {

/// Where a candidate wall lies, in the local frame of `sample` about `centre`: its spread
/// (2-98 %) along `across` (in the wall, across the axis) and along `axis`.
struct WallSpread {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d across = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double t_lo = 0.0, t_hi = 0.0;
  double h_lo = 0.0, h_hi = 0.0;
};

/// True when an end face reaches beyond `wall` (normal outward): among the sample points
/// `beyond_mm` to 10 × `beyond_mm` outside it, near either end of its spread along the axis
/// (within 5 % of that spread + 50 mm past its 2 % or 98 % point), the 30 mm slab across the
/// axis that holds the most holds at least 20 points along 80 % of the wall's spread across.
/// A face's plate ring runs along the whole wall at one height; supports or clutter beyond an
/// outer wall cover a stretch of it, and outliers are scattered.
[[nodiscard]] bool facePointsBeyond(const Plane& wall, const WallSpread& spread,
                                    const Cloud& sample, double beyond_mm);

}  // namespace towerscan::engine::faces_detail
