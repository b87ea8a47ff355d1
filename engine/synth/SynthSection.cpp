// The plan section of a segment: the plate ring, chamber walls and ribs of the end-face
// steel, and the inner surfaces seen through the open end (docs/SYNTH.md, "Section").

#include "engine/synth/SynthInternal.h"

#include <algorithm>

namespace towerscan::engine::synth {
namespace {

/// Parameter intervals [t0, t1] along an edge that are not free inner surface.
using Cuts = std::vector<std::pair<double, double>>;

}  // namespace

Section buildSection(const std::array<Vec2, 4>& quad, const SynthParams& p) {
  Section s;
  const double chamfer = p.chamfer_mm;
  for (std::size_t k = 0; k < 4; ++k) {
    if (chamfer > 0.0) {
      const Vec2& q = quad[k];
      s.outer.push_back(q + chamfer * (quad[(k + 3) % 4] - q).normalized());
      s.outer.push_back(q + chamfer * (quad[(k + 1) % 4] - q).normalized());
      s.side_edge[k] = 2 * k + 1;
    } else {
      s.outer.push_back(quad[k]);
      s.side_edge[k] = k;
    }
  }
  const std::size_t n = s.outer.size();
  std::vector<Vec2> dirs(n);
  std::vector<Vec2> bases(n);
  for (std::size_t i = 0; i < n; ++i) {
    dirs[i] = (s.outer[(i + 1) % n] - s.outer[i]).normalized();
    bases[i] = s.outer[i] + p.plate_mm * leftNormal(dirs[i]);
  }
  s.inner.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t prev = (i + n - 1) % n;
    s.inner[i] = intersectLines(bases[prev], dirs[prev], bases[i], dirs[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    s.steel.push_back({s.outer[i], s.outer[(i + 1) % n], s.inner[(i + 1) % n], s.inner[i]});
  }

  auto edgeParam = [&s, n](std::size_t edge, const Vec2& q) {
    return (q - s.inner[edge]).dot((s.inner[(edge + 1) % n] - s.inner[edge]).normalized());
  };
  std::vector<Cuts> cuts(n);
  const std::size_t bottom = s.side_edge[0];
  const std::size_t top = s.side_edge[2];
  const Vec2 bottom_dir = s.inner[(bottom + 1) % n] - s.inner[bottom];
  const Vec2 top_dir = s.inner[(top + 1) % n] - s.inner[top];
  for (int j = 1; j < p.cells; ++j) {
    const double f = static_cast<double>(j) / p.cells;
    const double fb = f + p.chamber_wall_offset_mm / (quad[1] - quad[0]).norm();
    const double ft = f + p.chamber_wall_offset_mm / (quad[2] - quad[3]).norm();
    const Vec2 b = quad[0] + fb * (quad[1] - quad[0]);
    const Vec2 t = quad[3] + ft * (quad[2] - quad[3]);
    const Vec2 d = (t - b).normalized();
    const Vec2 normal(d.y(), -d.x());  // towards the next cell (+x)
    const Vec2 left = b - 0.5 * p.chamber_wall_mm * normal;
    const Vec2 right = b + 0.5 * p.chamber_wall_mm * normal;
    const Vec2 bl = intersectLines(left, d, s.inner[bottom], bottom_dir);
    const Vec2 br = intersectLines(right, d, s.inner[bottom], bottom_dir);
    const Vec2 tr = intersectLines(right, d, s.inner[top], top_dir);
    const Vec2 tl = intersectLines(left, d, s.inner[top], top_dir);
    s.steel.push_back({bl, br, tr, tl});
    s.wall_points.push_back(b);
    s.wall_normals.push_back(normal);
    cuts[bottom].emplace_back(edgeParam(bottom, bl), edgeParam(bottom, br));
    cuts[top].emplace_back(edgeParam(top, tr), edgeParam(top, tl));
    s.inner_faces.push_back({bl, tl, j - 1});
    s.inner_faces.push_back({tr, br, j});
  }

  if (p.rib_depth_mm > 0.0) {
    for (std::size_t k = 0; k < 4; ++k) {
      const std::size_t e = s.side_edge[k];
      const Vec2 a = s.inner[e];
      const Vec2 u = (s.inner[(e + 1) % n] - a).normalized();
      const Vec2 inward = leftNormal(u);
      const double length = (s.inner[(e + 1) % n] - a).norm();
      const double margin = p.rib_depth_mm + 150.0;
      if (length <= 2.0 * margin) continue;
      const auto count =
          static_cast<int>(std::floor((length - 2.0 * margin) / p.rib_spacing_mm)) + 1;
      const double first = 0.5 * (length - (count - 1) * p.rib_spacing_mm);
      const Cuts walls = cuts[e];
      for (int r = 0; r < count; ++r) {
        const double at = first + r * p.rib_spacing_mm;
        const double t0 = at - 0.5 * p.rib_thickness_mm;
        const double t1 = at + 0.5 * p.rib_thickness_mm;
        const bool near_wall = std::any_of(walls.begin(), walls.end(), [&](const auto& w) {
          return t1 > std::min(w.first, w.second) - 150.0 &&
                 t0 < std::max(w.first, w.second) + 150.0;
        });
        if (near_wall) continue;
        const Vec2 b0 = a + t0 * u;
        const Vec2 b1 = a + t1 * u;
        const Vec2 d = p.rib_depth_mm * inward;
        s.steel.push_back({b0, b1, b1 + d, b0 + d});
        cuts[e].emplace_back(t0, t1);
        const int cell = s.cellOf(0.5 * (b0 + b1) + 0.5 * d);
        s.inner_faces.push_back({b0, b0 + d, cell});
        s.inner_faces.push_back({b1 + d, b1, cell});
        s.inner_faces.push_back({b0 + d, b1 + d, cell});
      }
    }
  }

  // The inner sides of the outer plates, between the walls and ribs standing on them.
  for (std::size_t e = 0; e < n; ++e) {
    auto& c = cuts[e];
    for (auto& interval : c) {
      if (interval.first > interval.second) std::swap(interval.first, interval.second);
    }
    std::sort(c.begin(), c.end());
    const Vec2 a = s.inner[e];
    const Vec2 ab = s.inner[(e + 1) % n] - a;
    const double length = ab.norm();
    const Vec2 u = ab / length;
    double from = 0.0;
    auto piece = [&](double t0, double t1) {
      if (t1 - t0 < 1.0) return;
      const Vec2 pa = a + t0 * u;
      const Vec2 pb = a + t1 * u;
      s.inner_faces.push_back({pa, pb, s.cellOf(0.5 * (pa + pb) + leftNormal(u))});
    };
    for (const auto& interval : c) {
      piece(from, interval.first);
      from = std::max(from, interval.second);
    }
    piece(from, length);
  }
  return s;
}

}  // namespace towerscan::engine::synth
