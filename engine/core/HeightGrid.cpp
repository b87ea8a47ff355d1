#include "engine/core/HeightGrid.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace towerscan::engine {
namespace {

bool before(const HeightCell& a, std::int32_t ix, std::int32_t iy) {
  return a.iy < iy || (a.iy == iy && a.ix < ix);
}

}  // namespace

const HeightCell* HeightGrid::find(const Eigen::Vector2d& plan_mm) const {
  if (!(cell_mm > 0.0)) return nullptr;
  const double fx = std::floor(plan_mm.x() / cell_mm);
  const double fy = std::floor(plan_mm.y() / cell_mm);
  constexpr double kLimit = 2e9;
  if (!(std::abs(fx) < kLimit && std::abs(fy) < kLimit)) return nullptr;
  const auto ix = static_cast<std::int32_t>(fx);
  const auto iy = static_cast<std::int32_t>(fy);
  const auto it =
      std::lower_bound(cells.begin(), cells.end(), 0,
                       [ix, iy](const HeightCell& c, int /*unused*/) { return before(c, ix, iy); });
  if (it == cells.end() || it->ix != ix || it->iy != iy) return nullptr;
  return &*it;
}

HeightGrid buildHeightGrid(const std::vector<Eigen::Vector2d>& plan_mm,
                           const std::vector<double>& height_mm, double cell_mm) {
  if (!(cell_mm > 0.0)) throw Error("faces", "the height grid's cell_mm must be positive");
  if (plan_mm.size() != height_mm.size())
    throw Error("faces", "height grid: " + std::to_string(plan_mm.size()) + " plan points but " +
                             std::to_string(height_mm.size()) + " heights");
  HeightGrid grid;
  grid.cell_mm = cell_mm;
  if (plan_mm.empty()) return grid;
  Eigen::Vector2d lo = plan_mm[0];
  Eigen::Vector2d hi = plan_mm[0];
  for (const auto& p : plan_mm) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const auto x0 = static_cast<std::int64_t>(std::floor(lo.x() / cell_mm));
  const auto y0 = static_cast<std::int64_t>(std::floor(lo.y() / cell_mm));
  const auto nx = static_cast<std::int64_t>(std::floor(hi.x() / cell_mm)) - x0 + 1;
  const auto ny = static_cast<std::int64_t>(std::floor(hi.y() / cell_mm)) - y0 + 1;
  constexpr std::int64_t kMaxCells = 50'000'000;
  if (nx * ny > kMaxCells)
    throw Error("faces", "height grid: the face spans " + std::to_string(nx) + " × " +
                             std::to_string(ny) + " cells of " + std::to_string(cell_mm) +
                             " mm; raise the cell size");
  // Dense accumulation over the face's bounding box: a face of 12.6 × 8.4 m holds 10,584
  // cells of 100 mm. Heights are millimetres from the plane, so plain sums keep precision.
  const auto n = static_cast<std::size_t>(nx * ny);
  std::vector<std::uint32_t> count(n, 0);
  std::vector<double> sum(n, 0.0);
  std::vector<double> sum2(n, 0.0);
  std::vector<Eigen::Vector2d> sum_plan(n, Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < plan_mm.size(); ++i) {
    const auto cx = static_cast<std::int64_t>(std::floor(plan_mm[i].x() / cell_mm)) - x0;
    const auto cy = static_cast<std::int64_t>(std::floor(plan_mm[i].y() / cell_mm)) - y0;
    const auto k = static_cast<std::size_t>(cy * nx + cx);
    ++count[k];
    sum[k] += height_mm[i];
    sum2[k] += height_mm[i] * height_mm[i];
    sum_plan[k] += plan_mm[i];
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (count[k] == 0) continue;
    HeightCell cell;
    cell.ix = static_cast<std::int32_t>(x0 + static_cast<std::int64_t>(k) % nx);
    cell.iy = static_cast<std::int32_t>(y0 + static_cast<std::int64_t>(k) / nx);
    cell.count = count[k];
    const double c = count[k];
    cell.mean_mm = sum[k] / c;
    cell.centroid_mm = sum_plan[k] / c;
    cell.std_mm =
        count[k] >= 2
            ? std::sqrt(std::max(0.0, (sum2[k] - c * cell.mean_mm * cell.mean_mm) / (c - 1.0)))
            : 0.0;
    grid.cells.push_back(cell);
  }
  return grid;
}

}  // namespace towerscan::engine
