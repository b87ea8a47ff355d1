#pragma once
/// A face's height field: per cell of a square grid over its plan frame, the mean height
/// of the face points above the fitted face plane, their count and standard deviation.

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace towerscan::engine {

/// One occupied cell: plan x in [ix, ix + 1) · cell_mm, y in [iy, iy + 1) · cell_mm.
struct HeightCell {
  std::int32_t ix = 0;
  std::int32_t iy = 0;
  std::uint32_t count = 0;
  /// Mean signed distance of the cell's points from the face plane, along Plane::normal, mm.
  double mean_mm = 0.0;
  /// Their standard deviation (n − 1 in the denominator; 0 for a single point), mm.
  double std_mm = 0.0;
  /// Where the points lie: their plan centroid, mm. A plate that fills part of a cell has
  /// its heights there, not at the cell's centre.
  Eigen::Vector2d centroid_mm = Eigen::Vector2d::Zero();

  /// 1-sigma uncertainty of mean_mm, std/√n; infinite below two points (unknown).
  [[nodiscard]] double uncertaintyMm() const {
    return count >= 2 ? std_mm / std::sqrt(static_cast<double>(count))
                      : std::numeric_limits<double>::infinity();
  }
};

/// Only occupied cells are kept, sorted by (iy, ix). An empty grid (cell_mm 0) means none
/// was computed (e.g. an analysis stored before grids existed).
struct HeightGrid {
  double cell_mm = 0.0;
  std::vector<HeightCell> cells;

  [[nodiscard]] bool empty() const { return cells.empty(); }
  /// The cell's centre in the plan frame, mm.
  [[nodiscard]] Eigen::Vector2d centre(const HeightCell& cell) const {
    return {(cell.ix + 0.5) * cell_mm, (cell.iy + 0.5) * cell_mm};
  }
  /// The cell holding plan point `plan_mm`, or null when that cell is unoccupied.
  [[nodiscard]] const HeightCell* find(const Eigen::Vector2d& plan_mm) const;
};

/// The grid of `plan_mm[i]` with heights `height_mm[i]`. Linear in the points. Throws
/// Error("faces", …) when the sizes differ or cell_mm is not positive.
[[nodiscard]] HeightGrid buildHeightGrid(const std::vector<Eigen::Vector2d>& plan_mm,
                                         const std::vector<double>& height_mm, double cell_mm);

}  // namespace towerscan::engine
