#include "engine/contours/Contour.h"

#include <algorithm>
#include <cmath>

namespace towerscan::engine {

void finishContour(ContourResult& result) {
  for (Ring& ring : result.rings) {
    if ((signedArea(ring) > 0.0) != ring.is_outer) {
      std::reverse(ring.vertices_mm.begin(), ring.vertices_mm.end());
    }
  }
  std::vector<double> areas;
  areas.reserve(result.rings.size());
  std::vector<std::size_t> order(result.rings.size());
  for (std::size_t i = 0; i < result.rings.size(); ++i) {
    order[i] = i;
    areas.push_back(std::abs(signedArea(result.rings[i])));
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (result.rings[a].is_outer != result.rings[b].is_outer) return result.rings[a].is_outer;
    return areas[a] > areas[b];
  });
  std::vector<Ring> sorted;
  sorted.reserve(order.size());
  for (std::size_t i : order) sorted.push_back(std::move(result.rings[i]));
  result.rings = std::move(sorted);
  result.outer_length_mm = !result.rings.empty() && result.rings.front().is_outer
                               ? perimeter(result.rings.front())
                               : 0.0;
  result.boundary_point_count = result.boundary_points_mm.size();
}

}  // namespace towerscan::engine
