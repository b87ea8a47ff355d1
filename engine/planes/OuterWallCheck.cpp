// The end-face stage's check of a wall taken as outer; see OuterWallCheck.h. Seen through a
// lying segment's open end, the inner plate surfaces are the outermost walls in view and no
// plate lies behind them; the face's plate ring, in the face plane beyond them, shows them.
#include "engine/planes/OuterWallCheck.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace towerscan::engine::faces_detail {

bool facePointsBeyond(const Plane& wall, const WallSpread& spread, const Cloud& sample,
                      double beyond_mm) {
  constexpr std::size_t kBins = 10;
  constexpr std::size_t kMinBins = 8;
  constexpr std::size_t kMinPoints = 20;
  constexpr double kSlabMm = 30.0;
  const double width = spread.t_hi - spread.t_lo;
  if (!(width > 0.0)) return false;
  const double past = 0.05 * (spread.h_hi - spread.h_lo) + 50.0;
  std::vector<Eigen::Vector2d> th;  // (t, h) of the points beyond, at the ends
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const double d = wall.signedDistance(sample.world(i));
    if (!(d > beyond_mm && d < 10.0 * beyond_mm)) continue;
    const Eigen::Vector3d q = sample.points[i].cast<double>() - spread.centre;
    const double t = spread.across.dot(q), h = spread.axis.dot(q);
    const bool at_end =
        (h > spread.h_lo - past && h < spread.h_lo) || (h > spread.h_hi && h < spread.h_hi + past);
    if (at_end && t > spread.t_lo && t < spread.t_hi) th.emplace_back(t, h);
  }
  if (th.size() < kMinPoints) return false;
  // The densest slab: a window of kSlabMm starting at each point's height.
  std::sort(th.begin(), th.end(), [](const auto& a, const auto& b) { return a.y() < b.y(); });
  std::size_t best = 0, best_first = 0;
  for (std::size_t first = 0, last = 0; first < th.size(); ++first) {
    while (last < th.size() && th[last].y() < th[first].y() + kSlabMm) ++last;
    if (last - first > best) {
      best = last - first;
      best_first = first;
    }
  }
  if (best < kMinPoints) return false;
  std::array<bool, kBins> seen{};
  for (std::size_t k = best_first; k < best_first + best; ++k) {
    const double share = (th[k].x() - spread.t_lo) / width;
    seen[std::min(kBins - 1, static_cast<std::size_t>(share * static_cast<double>(kBins)))] = true;
  }
  return static_cast<std::size_t>(std::count(seen.begin(), seen.end(), true)) >= kMinBins;
}

}  // namespace towerscan::engine::faces_detail
