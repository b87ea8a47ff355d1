// The end-face stage's parallel ranges and isolation test; see EndFacesPoints.h.
#include "engine/planes/EndFacesPoints.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace towerscan::engine::faces_detail {

void forEachRange(std::size_t n, int ranges,
                  const std::function<void(int, std::size_t, std::size_t)>& body) {
#pragma omp parallel for num_threads(ranges) schedule(static, 1)
  for (int t = 0; t < ranges; ++t)
    body(t, n * static_cast<std::size_t>(t) / static_cast<std::size_t>(ranges),
         n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(ranges));
}

// Face points with fewer than min_neighbours others within radius_mm are isolated: outliers
// crossing the slab. On a grid of cells whose diagonal is the radius, a point sharing its
// cell with min_neighbours others passes at once (nearly every point of a dense face); only
// the rest are measured against the 5 × 5 cells around them. So one pass whatever the
// face's density, and the same verdict as the neighbour search it replaces.
std::vector<std::uint32_t> connectedOnGrid(const Cloud& cloud,
                                           const std::vector<std::uint32_t>& on_face,
                                           const Eigen::Vector3d& normal, double radius_mm,
                                           std::size_t min_neighbours) {
  if (on_face.empty()) return {};
  const Eigen::Vector3f e1 = normal.unitOrthogonal().cast<float>();
  const Eigen::Vector3f e2 = normal.cast<float>().cross(e1);
  std::vector<Eigen::Vector2f> uv =
      hugeVector<Eigen::Vector2f>(on_face.size(), Eigen::Vector2f::Zero());
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  for (std::size_t k = 0; k < on_face.size(); ++k) {
    const auto& p = cloud.points[on_face[k]];
    uv[k] = {e1.dot(p), e2.dot(p)};
    lo = lo.cwiseMin(uv[k]);
    hi = hi.cwiseMax(uv[k]);
  }
  // At most 16M cells (a 12.6 × 8.4 m face at 25 mm / √2 holds 340k).
  const double area =
      (static_cast<double>(hi.x() - lo.x()) + 1.0) * (static_cast<double>(hi.y() - lo.y()) + 1.0);
  const double cell = std::max(radius_mm / std::sqrt(2.0), std::sqrt(area / 16e6));
  // Cells wider than radius/√2 (a huge sparse face) reach further than 2 cells.
  const auto reach = static_cast<std::ptrdiff_t>(std::ceil(radius_mm / cell));
  const auto inv = static_cast<float>(1.0 / cell);
  const auto cols = static_cast<std::size_t>((hi.x() - lo.x()) * inv) + 1;
  const auto rows = static_cast<std::size_t>((hi.y() - lo.y()) * inv) + 1;
  std::vector<std::uint32_t> start(cols * rows + 1, 0);
  std::vector<std::uint32_t> cell_of = hugeVector<std::uint32_t>(on_face.size());
  for (std::size_t k = 0; k < on_face.size(); ++k) {
    const auto c = std::min(cols - 1, static_cast<std::size_t>((uv[k].x() - lo.x()) * inv));
    const auto r = std::min(rows - 1, static_cast<std::size_t>((uv[k].y() - lo.y()) * inv));
    cell_of[k] = static_cast<std::uint32_t>(r * cols + c);
    ++start[cell_of[k] + 1];
  }
  for (std::size_t c = 0; c < cols * rows; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  std::vector<std::uint32_t> members = hugeVector<std::uint32_t>(on_face.size());
  for (std::size_t k = 0; k < on_face.size(); ++k)
    members[fill[cell_of[k]]++] = static_cast<std::uint32_t>(k);
  const auto r2 = static_cast<float>(radius_mm * radius_mm);
  std::vector<std::uint32_t> out;
  reserveHuge(out, on_face.size());
  for (std::size_t k = 0; k < on_face.size(); ++k) {
    const std::size_t own = cell_of[k];
    bool connected = start[own + 1] - start[own] > min_neighbours;
    const auto c = static_cast<std::ptrdiff_t>(own % cols),
               r = static_cast<std::ptrdiff_t>(own / cols);
    std::size_t near = 0;
    for (std::ptrdiff_t rr = std::max<std::ptrdiff_t>(0, r - reach);
         !connected &&
         rr <= std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(rows) - 1, r + reach);
         ++rr) {
      for (std::ptrdiff_t cc = std::max<std::ptrdiff_t>(0, c - reach);
           !connected &&
           cc <= std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(cols) - 1, c + reach);
           ++cc) {
        const auto cell_index = static_cast<std::size_t>(rr) * cols + static_cast<std::size_t>(cc);
        for (std::uint32_t m = start[cell_index]; m < start[cell_index + 1]; ++m) {
          if (members[m] != k && (uv[members[m]] - uv[k]).squaredNorm() <= r2) ++near;
        }
        connected = near >= min_neighbours;
      }
    }
    if (connected) out.push_back(on_face[k]);
  }
  return out;
}

}  // namespace towerscan::engine::faces_detail
