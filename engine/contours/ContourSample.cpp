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
// Each pick's own figure is kept beside it, so that a point is compared without reading the
// earlier picks back from the plan points (a cache miss each on a 6M-point face).
struct alignas(64) CellPicks {
  std::uint32_t centre = kNone;
  std::array<std::uint32_t, 4> extreme = {kNone, kNone, kNone, kNone};
  double centre_dist = 0.0;
  std::array<double, 4> value = {};  // x, x, y, y of the extremes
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

  // The tiles that hold points first, so that the cells are allocated once.
  std::vector<std::uint32_t> tile(tcols * trows, kNone);
  std::uint32_t tiles = 0;
  const auto tileOf = [&](std::size_t c, std::size_t r) -> std::uint32_t& {
    return tile[(r / kTile) * tcols + c / kTile];
  };
  for (const auto& p : plan_points_mm) {
    const auto [c, r] = cellOf(p);
    if (auto& t = tileOf(c, r); t == kNone) t = tiles++;
  }
  std::vector<CellPicks> cells;
  reserveHuge(cells, static_cast<std::size_t>(tiles) * kTile * kTile);
  cells.resize(static_cast<std::size_t>(tiles) * kTile * kTile);
  const auto at = [](std::uint32_t t, std::size_t c, std::size_t r) {
    return static_cast<std::size_t>(t) * kTile * kTile + (r % kTile) * kTile + c % kTile;
  };
  const auto slot = [&](std::size_t c, std::size_t r) -> const CellPicks* {
    const std::uint32_t t = tileOf(c, r);
    return t == kNone ? nullptr : &cells[at(t, c, r)];
  };
  // A face's points come in no spatial order: each visits a cell far from the last one's,
  // so the cell kPrefetch points ahead is fetched while this one is compared.
  constexpr std::size_t kPrefetch = 16;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + kPrefetch < n) {
      const auto [c, r] = cellOf(plan_points_mm[i + kPrefetch]);
      __builtin_prefetch(&cells[at(tileOf(c, r), c, r)], 1);
    }
    const Eigen::Vector2d& p = plan_points_mm[i];
    const auto [c, r] = cellOf(p);
    CellPicks& k = cells[at(tileOf(c, r), c, r)];
    // Offset from the cell centre, in cells: the fraction of the scaled coordinate less ½.
    const Eigen::Vector2d q = (p - lo) * inv;
    const double dx = q.x() - std::floor(q.x()) - 0.5, dy = q.y() - std::floor(q.y()) - 0.5;
    const double dist = dx * dx + dy * dy;
    const auto u = static_cast<std::uint32_t>(i);
    if (k.centre == kNone) {
      k.centre = u;
      k.extreme = {u, u, u, u};
      k.centre_dist = dist;
      k.value = {p.x(), p.x(), p.y(), p.y()};
      continue;
    }
    if (dist < k.centre_dist) {
      k.centre = u;
      k.centre_dist = dist;
    }
    if (p.x() < k.value[0]) {
      k.extreme[0] = u;
      k.value[0] = p.x();
    }
    if (p.x() > k.value[1]) {
      k.extreme[1] = u;
      k.value[1] = p.x();
    }
    if (p.y() < k.value[2]) {
      k.extreme[2] = u;
      k.value[2] = p.y();
    }
    if (p.y() > k.value[3]) {
      k.extreme[3] = u;
      k.value[3] = p.y();
    }
  }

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
