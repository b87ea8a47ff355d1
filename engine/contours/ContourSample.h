#pragma once
/// A bounded, well-spread sample of a face's plan points for the contour: one point per
/// grid cell, plus the rim points of cells at the face's edge, so that the contour costs
/// what the face's area at the cell size sets, not what its point count does.

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace towerscan::engine {

struct ContourSampleParams {
  /// Grid cell, mm: the largest at which the paper's smallest alpha (5 mm) still keeps the
  /// sample's own triangles with room for jitter (circumradius about cell/√2 = 2.1 mm); a
  /// face sparser than this keeps every point.
  double cell_mm = 3.0;
  /// The cell grows when the face's bounding box would need more cells than this.
  std::size_t max_cells = 64'000'000;
  /// When the sample would keep at least this share of the points, all are kept.
  double keep_all_share = 0.9;
};

struct ContourSample {
  std::vector<Eigen::Vector2d> points_mm;
  double cell_mm = 0.0;
  std::size_t occupied_cells = 0;
  bool all_points = false;  ///< the face was too sparse to thin
};

/// Per occupied cell, the point nearest the cell's centre; in a cell with an empty side
/// neighbour (the face's rim, a hole or a gap), also the point furthest towards each
/// empty side, so the outline keeps the rim's own points. Deterministic. Throws
/// Error("contours", …) on a non-positive cell or a non-finite point.
[[nodiscard]] ContourSample contourSample(const std::vector<Eigen::Vector2d>& plan_points_mm,
                                          const ContourSampleParams& params);

}  // namespace towerscan::engine
