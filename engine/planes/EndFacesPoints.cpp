// The end-face stage's parallel ranges, point mask and isolation test; see EndFacesPoints.h.
#include "engine/planes/EndFacesPoints.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace towerscan::engine::faces_detail {

std::vector<std::uint32_t> thinEvenly(const std::vector<std::uint32_t>& indices,
                                      std::size_t limit) {
  if (indices.size() <= limit) return indices;
  std::vector<std::uint32_t> out(limit);
  for (std::size_t k = 0; k < limit; ++k) out[k] = indices[k * indices.size() / limit];
  return out;
}

void forEachRange(std::size_t n, int ranges,
                  const std::function<void(int, std::size_t, std::size_t)>& body) {
  const auto bound = [&](int t) {
    if (t == ranges) return n;
    return n * static_cast<std::size_t>(t) / static_cast<std::size_t>(ranges) & ~std::size_t{63};
  };
#pragma omp parallel for num_threads(ranges) schedule(static, 1)
  for (int t = 0; t < ranges; ++t) body(t, bound(t), bound(t + 1));
}

std::size_t PointMask::count(unsigned l) const {
  std::size_t total = 0;
  for (const auto& c : counts_) total += c[l];
  return total;
}

// One thread: the pass is light (eight mask bytes a load), and a parallel region would leave
// its other threads spinning through the serial work that follows, which costs more CPU.
std::vector<std::uint32_t> PointMask::select(unsigned l, std::size_t limit) const {
  const std::size_t total = count(l);
  const std::size_t m = std::min(total, limit);
  std::vector<std::uint32_t> out;
  reserveHuge(out, m);
  out.resize(m);
  if (m == 0) return out;
  const auto bit = static_cast<std::uint8_t>(1u << l);
  const std::uint64_t word_bits = 0x0101010101010101ull * bit;
  std::size_t rank = 0, k = 0, want = 0;  // want: the rank of pick k, k · total / m
  for (std::size_t i = 0; i < n_ && k < m;) {
    if (i + 8 <= n_) {
      std::uint64_t word = 0;
      std::memcpy(&word, &mask_[i], sizeof word);
      if ((word & word_bits) == 0) {
        i += 8;
        continue;
      }
    }
    if ((mask_[i] & bit) != 0) {
      if (rank == want) {
        out[k] = static_cast<std::uint32_t>(i);
        ++k;
        want = k * total / m;
      }
      ++rank;
    }
    ++i;
  }
  return out;
}

// On a grid of cells whose diagonal is the radius, a point sharing its cell with
// min_neighbours others passes at once (nearly every point of a dense face). A point of a
// sparse cell counts first the cells around that lie wholly within the radius (the face's
// rim points pass so); only for the rest are the points of the cells the radius cuts gathered
// and measured. So a few streaming passes and no storage a point, whatever the face's density,
// and the same verdict as a neighbour search.
Eigen::Vector3d dropIsolated(const Cloud& cloud, std::vector<std::uint32_t>& on_face,
                             const Eigen::Vector3d& normal, double radius_mm,
                             std::size_t min_neighbours) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  if (on_face.empty()) return sum;
  const Eigen::Vector3f e1 = normal.unitOrthogonal().cast<float>();
  const Eigen::Vector3f e2 = normal.cast<float>().cross(e1);
  const auto uvOf = [&](std::uint32_t i) {
    const auto& p = cloud.points[i];
    return Eigen::Vector2f(e1.dot(p), e2.dot(p));
  };
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  for (const auto i : on_face) {
    const Eigen::Vector2f uv = uvOf(i);
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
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
  const auto cellOf = [&](const Eigen::Vector2f& uv) {
    const auto c = std::min(cols - 1, static_cast<std::size_t>((uv.x() - lo.x()) * inv));
    const auto r = std::min(rows - 1, static_cast<std::size_t>((uv.y() - lo.y()) * inv));
    return r * cols + c;
  };
  std::vector<std::uint32_t> count = hugeVector<std::uint32_t>(cols * rows, 0);
  for (const auto i : on_face) ++count[cellOf(uvOf(i))];
  const auto sparse = [&](std::size_t c) { return count[c] > 0 && count[c] <= min_neighbours; };

  struct Probe {
    Eigen::Vector2f uv;
    std::uint32_t k;  // position in on_face
    std::size_t cell;
    std::size_t near = 0;
  };
  std::vector<Probe> probes;
  for (std::size_t k = 0; k < on_face.size(); ++k) {
    const Eigen::Vector2f uv = uvOf(on_face[k]);
    if (const std::size_t c = cellOf(uv); sparse(c))
      probes.push_back({uv, static_cast<std::uint32_t>(k), c});
  }
  // Each cell within reach of a probe's, wholly inside its radius, wholly outside or cut; with
  // a margin far above the float rounding of a point's cell, so that "wholly" is certain.
  enum class Cover { Inside, Outside, Cut };
  const double margin_mm = 0.05;
  const auto cover = [&](const Probe& p, std::size_t n) {
    const double x0 = lo.x() + static_cast<double>(n % cols) * cell;
    const double y0 = lo.y() + static_cast<double>(n / cols) * cell;
    const double px = p.uv.x(), py = p.uv.y();
    const double far_x = std::max(std::abs(px - x0), std::abs(px - x0 - cell));
    const double far_y = std::max(std::abs(py - y0), std::abs(py - y0 - cell));
    const double near_x = std::max({0.0, x0 - px, px - x0 - cell});
    const double near_y = std::max({0.0, y0 - py, py - y0 - cell});
    if (std::hypot(far_x, far_y) < radius_mm - margin_mm) return Cover::Inside;
    if (std::hypot(near_x, near_y) > radius_mm + margin_mm) return Cover::Outside;
    return Cover::Cut;
  };
  const auto around = [&](std::size_t c, const auto& visit) {
    const auto cc = static_cast<std::ptrdiff_t>(c % cols),
               rr = static_cast<std::ptrdiff_t>(c / cols);
    for (auto r = std::max<std::ptrdiff_t>(0, rr - reach);
         r <= std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(rows) - 1, rr + reach); ++r)
      for (auto q = std::max<std::ptrdiff_t>(0, cc - reach);
           q <= std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(cols) - 1, cc + reach); ++q)
        visit(static_cast<std::size_t>(r) * cols + static_cast<std::size_t>(q));
  };
  std::vector<std::uint8_t> cut(cols * rows, 0);  // cut cells of the probes still in doubt
  bool doubt = false;
  for (auto& p : probes) {
    around(p.cell, [&](std::size_t n) {
      if (count[n] != 0 && cover(p, n) == Cover::Inside) p.near += count[n] - (n == p.cell);
    });
    if (p.near >= min_neighbours) continue;
    doubt = true;
    around(p.cell, [&](std::size_t n) {
      if (count[n] != 0 && cover(p, n) == Cover::Cut) cut[n] = 1;
    });
  }

  std::vector<std::uint32_t> isolated;
  if (doubt) {
    std::vector<std::uint32_t> start(cols * rows + 1, 0);
    for (std::size_t c = 0; c < count.size(); ++c)
      start[c + 1] = start[c] + (cut[c] != 0 ? count[c] : 0);
    std::vector<Eigen::Vector2f> gathered(start.back());
    std::vector<std::uint32_t> gathered_k(start.back());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < on_face.size(); ++k) {
      const Eigen::Vector2f uv = uvOf(on_face[k]);
      if (const std::size_t c = cellOf(uv); cut[c] != 0) {
        gathered[fill[c]] = uv;
        gathered_k[fill[c]++] = static_cast<std::uint32_t>(k);
      }
    }
    const auto r2 = static_cast<float>(radius_mm * radius_mm);
    for (auto& p : probes) {
      if (p.near >= min_neighbours) continue;
      around(p.cell, [&](std::size_t n) {
        if (count[n] == 0 || cover(p, n) != Cover::Cut) return;
        for (std::uint32_t o = start[n]; o < start[n + 1]; ++o)
          p.near += gathered_k[o] != p.k && (gathered[o] - p.uv).squaredNorm() <= r2;
      });
      if (p.near < min_neighbours) isolated.push_back(p.k);
    }
  }
  std::sort(isolated.begin(), isolated.end());
  std::size_t w = 0, d = 0;
  for (std::size_t k = 0; k < on_face.size(); ++k) {
    if (d < isolated.size() && isolated[d] == k) {
      ++d;
      continue;
    }
    sum += cloud.points[on_face[k]].cast<double>();
    on_face[w++] = on_face[k];
  }
  on_face.resize(w);
  return sum;
}

}  // namespace towerscan::engine::faces_detail
