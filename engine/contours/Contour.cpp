#include "engine/contours/Contour.h"

#include "engine/core/Error.h"
#include "engine/spatial/KdTree.h"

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

std::vector<Eigen::Vector2d> outerBoundaryPoints(const ContourResult& result,
                                                 double sample_step_mm) {
  if (!(sample_step_mm > 0.0)) throw Error("contours", "the sampling step must be positive");
  if (result.rings.empty() || !result.rings.front().is_outer) return {};
  std::vector<Eigen::Vector2d> samples;
  std::vector<std::size_t> ring_of;
  for (std::size_t r = 0; r < result.rings.size(); ++r) {
    const auto& v = result.rings[r].vertices_mm;
    for (std::size_t i = 0, n = v.size(); i < n; ++i) {
      const Eigen::Vector2d edge = v[(i + 1) % n] - v[i];
      const auto pieces = std::max<std::size_t>(
          1, static_cast<std::size_t>(std::ceil(edge.norm() / sample_step_mm)));
      for (std::size_t k = 0; k < pieces; ++k) {
        samples.push_back(v[i] + (static_cast<double>(k) / static_cast<double>(pieces)) * edge);
        ring_of.push_back(r);
      }
    }
  }
  const KdTree2d tree(samples);
  std::vector<Eigen::Vector2d> outer;
  for (const Eigen::Vector2d& p : result.boundary_points_mm) {
    if (ring_of[tree.nearest(p).index] == 0) outer.push_back(p);
  }
  return outer;
}

}  // namespace towerscan::engine
