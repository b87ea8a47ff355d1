#pragma once
/// Rigid motions of a whole cloud.

#include "engine/core/Cloud.h"

#include <Eigen/Geometry>

namespace towerscan::engine {

/// `cloud` moved by `motion`: its origin moved, its float points (relative to the origin)
/// only turned, so a cloud kilometres away keeps its precision; stations kept.
[[nodiscard]] Cloud moved(const Cloud& cloud, const Eigen::Isometry3d& motion);

}  // namespace towerscan::engine
