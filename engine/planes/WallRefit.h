#pragma once
/// The end-face stage's outer walls refitted on the whole cloud within the section, and the
/// segment axis taken from them (EndFaces.cpp, step 3b).

#include "engine/core/Cloud.h"
#include "engine/core/Geometry.h"
#include "engine/planes/EndFaces.h"
#include "engine/planes/PlaneSegmentation.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace towerscan::engine::faces_detail {

/// The walls' planes, in order.
[[nodiscard]] std::vector<Plane> planesOf(const std::vector<DetectedPlane>& walls);

/// The walls' inliers' heights along `axis_f` (local frame), wall after wall.
[[nodiscard]] std::vector<float> wallHeights(const Cloud& cloud,
                                             const std::vector<DetectedPlane>& walls,
                                             const Eigen::Vector3f& axis_f);

/// Each wall's plane refitted (at most max_fit_points, beyond reject_k × rms rejected) on its
/// inliers inside the walls across it (`found`: the planes the inliers were taken with, normals
/// outward) and, when `ends` is known, between the segment's ends along `axis_f` by band_mm;
/// normals kept outward.
void refitWalls(const Cloud& cloud, std::vector<DetectedPlane>& walls,
                const std::vector<Plane>& found, const Eigen::Vector3f& axis_f,
                const std::optional<std::pair<double, double>>& ends, const EndFaceParams& params);

/// The direction across the walls' normals, signed as `axis`; `axis` when no two walls cross.
[[nodiscard]] Eigen::Vector3d axisOfWalls(const std::vector<DetectedPlane>& walls,
                                          const Eigen::Vector3d& axis);

}  // namespace towerscan::engine::faces_detail
