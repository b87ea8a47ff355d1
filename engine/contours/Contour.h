#pragma once
/// The result every contour method gives for one end face, in the face's plan frame.

#include "engine/core/Geometry.h"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace towerscan::engine {

/// Outer and inner boundaries of one end face, plan frame, mm.
struct ContourResult {
  /// Outer rings counter-clockwise (is_outer), holes clockwise; outer rings first,
  /// each group by decreasing area, so rings.front() is the largest outer ring.
  std::vector<Ring> rings;
  /// Every boundary point the method found (outer and inner), for the extremum
  /// corner method and the metrics.
  std::vector<Eigen::Vector2d> boundary_points_mm;
  /// "alpha", "multiscale_alpha" or "raster", with its main parameters.
  std::string method;
  /// Perimeter of the largest outer ring, mm.
  double outer_length_mm = 0.0;
  std::size_t boundary_point_count = 0;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// The boundary points nearer to the largest outer ring than to any other ring: the
/// outer outline's points, for corner fits, without those of holes and stray islands.
/// Rings are sampled every sample_step_mm for the comparison; empty without rings.
[[nodiscard]] std::vector<Eigen::Vector2d> outerBoundaryPoints(const ContourResult& result,
                                                               double sample_step_mm = 5.0);

/// Orients every ring by its `is_outer` flag, sorts them as ContourResult::rings
/// documents and fills outer_length_mm and boundary_point_count. Used by every method.
void finishContour(ContourResult& result);

}  // namespace towerscan::engine
