// The contour's grid sample. Cells are kept in 16 × 16-cell tiles allocated only where
// points fall: a 12.6 × 8.4 m face at 2 mm spans 26M cells but its plates touch a few
// thousand tiles.
#include "engine/contours/ContourSample.h"

#include "engine/core/Error.h"
#include "engine/core/HugePages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "contours";
constexpr std::size_t kTile = 16;
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// Indices of the points a cell keeps: nearest its centre, and extremes in −x, +x, −y, +y.
struct CellPicks {
  std::uint32_t centre = kNone;
  std::array<std::uint32_t, 4> extreme = {kNone, kNone, kNone, kNone};
};

}  // namespace

ContourSample contourSample(const std::vector<Eigen::Vector2d>& plan_points_mm,
                            const ContourSampleParams& params) {
  if (!(params.cell_mm > 0.0) || !std::isfinite(params.cell_mm))
    throw Error(kStage, "the contour sample's cell must be a positive number of mm");
  ContourSample out;
  const std::size_t n = plan_points_mm.size();
  const auto keepAll = [&] {
    out.points_mm = plan_points_mm;
    out.all_points = true;
    out.occupied_cells = n;
  };
  if (n < 3 || n > kNone) {
    keepAll();
    return out;
  }
  Eigen::Vector2d lo = plan_points_mm.front(), hi = lo;
  for (const auto& p : plan_points_mm) {
    if (!p.allFinite()) throw Error(kStage, "a plan point is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d extent = hi - lo;
  double cell = params.cell_mm;
  const double need = (extent.x() / cell + 1.0) * (extent.y() / cell + 1.0);
  if (need > static_cast<double>(params.max_cells))
    cell *= std::sqrt(need / static_cast<double>(params.max_cells));
  out.cell_mm = cell;
  const double inv = 1.0 / cell;
  const auto cols = static_cast<std::size_t>(extent.x() * inv) + 1;
  const auto rows = static_cast<std::size_t>(extent.y() * inv) + 1;
  const std::size_t tcols = (cols + kTile - 1) / kTile, trows = (rows + kTile - 1) / kTile;
  const auto cellOf = [&](const Eigen::Vector2d& p) {
    return std::pair{std::min(cols - 1, static_cast<std::size_t>((p.x() - lo.x()) * inv)),
                     std::min(rows - 1, static_cast<std::size_t>((p.y() - lo.y()) * inv))};
  };

  // The points grouped by tile (stable, so each tile's come in input order), then each
  // tile's cells filled from its own points: a face's points come in no spatial order, and
  // visiting the cells point by point missed the caches at every point.
  std::vector<std::uint32_t> tile(tcols * trows, kNone);
  const auto tileOf = [&](std::size_t c, std::size_t r) -> std::uint32_t& {
    return tile[(r / kTile) * tcols + c / kTile];
  };
  std::vector<std::uint32_t> offset = {0};
  for (const auto& p : plan_points_mm) {
    const auto [c, r] = cellOf(p);
    auto& t = tileOf(c, r);
    if (t == kNone) {
      t = static_cast<std::uint32_t>(offset.size() - 1);
      offset.push_back(0);
    }
    ++offset[t + 1];
  }
  const auto tiles = static_cast<std::uint32_t>(offset.size() - 1);
  for (std::size_t t = 0; t < tiles; ++t) offset[t + 1] += offset[t];
  std::vector<std::uint32_t> order = hugeVector<std::uint32_t>(n);
  {
    std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const auto [c, r] = cellOf(plan_points_mm[i]);
      order[fill[tileOf(c, r)]++] = static_cast<std::uint32_t>(i);
    }
  }
  std::vector<CellPicks> cells(static_cast<std::size_t>(tiles) * kTile * kTile);
  const auto slot = [&](std::size_t c, std::size_t r) -> const CellPicks* {
    const std::uint32_t t = tileOf(c, r);
    if (t == kNone) return nullptr;
    return &cells[static_cast<std::size_t>(t) * kTile * kTile + (r % kTile) * kTile + c % kTile];
  };
  // Offset from the cell centre, in cells: the fraction of the scaled coordinate less ½.
  const auto centreDist = [&](std::uint32_t i) {
    const Eigen::Vector2d q = (plan_points_mm[i] - lo) * inv;
    const double dx = q.x() - std::floor(q.x()) - 0.5, dy = q.y() - std::floor(q.y()) - 0.5;
    return dx * dx + dy * dy;
  };
  constexpr std::size_t kPrefetch = 8;
  for (std::size_t j = 0; j < n; ++j) {
    if (j + kPrefetch < n) __builtin_prefetch(&plan_points_mm[order[j + kPrefetch]]);
    const std::uint32_t u = order[j];
    const Eigen::Vector2d& p = plan_points_mm[u];
    const auto [c, r] = cellOf(p);
    CellPicks& k = cells[static_cast<std::size_t>(tileOf(c, r)) * kTile * kTile +
                         (r % kTile) * kTile + c % kTile];
    if (k.centre == kNone) {
      k.centre = u;
      k.extreme = {u, u, u, u};
      continue;
    }
    if (centreDist(u) < centreDist(k.centre)) k.centre = u;
    if (p.x() < plan_points_mm[k.extreme[0]].x()) k.extreme[0] = u;
    if (p.x() > plan_points_mm[k.extreme[1]].x()) k.extreme[1] = u;
    if (p.y() < plan_points_mm[k.extreme[2]].y()) k.extreme[2] = u;
    if (p.y() > plan_points_mm[k.extreme[3]].y()) k.extreme[3] = u;
  }
  order = {};

  // Picks in tile order (spatially coherent, which the triangulation's sort likes).
  std::vector<std::uint32_t> picks;
  const auto occupied = [&](std::size_t c, std::size_t r, int dc, int dr) {
    const auto cc = static_cast<std::ptrdiff_t>(c) + dc, rr = static_cast<std::ptrdiff_t>(r) + dr;
    if (cc < 0 || rr < 0 || cc >= static_cast<std::ptrdiff_t>(cols) ||
        rr >= static_cast<std::ptrdiff_t>(rows))
      return false;
    const CellPicks* k = slot(static_cast<std::size_t>(cc), static_cast<std::size_t>(rr));
    return k != nullptr && k->centre != kNone;
  };
  constexpr std::array<std::array<int, 2>, 4> kSide = {{{-1, 0}, {1, 0}, {0, -1}, {0, 1}}};
  for (std::size_t tr = 0; tr < trows; ++tr) {
    for (std::size_t tc = 0; tc < tcols; ++tc) {
      if (tile[tr * tcols + tc] == kNone) continue;
      for (std::size_t r = tr * kTile; r < std::min(rows, (tr + 1) * kTile); ++r) {
        for (std::size_t c = tc * kTile; c < std::min(cols, (tc + 1) * kTile); ++c) {
          const CellPicks& k = *slot(c, r);
          if (k.centre == kNone) continue;
          ++out.occupied_cells;
          picks.push_back(k.centre);
          for (std::size_t s = 0; s < 4; ++s) {
            if (occupied(c, r, kSide[s][0], kSide[s][1])) continue;
            const std::uint32_t e = k.extreme[s];
            if (std::find(picks.end() -
                              static_cast<std::ptrdiff_t>(std::min<std::size_t>(picks.size(), 5)),
                          picks.end(), e) == picks.end())
              picks.push_back(e);
          }
        }
      }
    }
  }
  if (static_cast<double>(picks.size()) >= params.keep_all_share * static_cast<double>(n)) {
    const std::size_t cells_seen = out.occupied_cells;
    keepAll();
    out.occupied_cells = cells_seen;
    return out;
  }
  out.points_mm.reserve(picks.size());
  for (const auto i : picks) out.points_mm.push_back(plan_points_mm[i]);
  return out;
}

}  // namespace towerscan::engine
