#pragma once
/// Plan-point fixtures with known outlines for the contour and metrics tests.

#include "engine/core/Geometry.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace towerscan::engine::fixtures {

/// A rectangle [0, w] × [0, h] as a counter-clockwise ring.
inline Ring rectangle(double w, double h, bool is_outer = true, Eigen::Vector2d at = {0, 0}) {
  Ring ring;
  ring.vertices_mm = {at, at + Eigen::Vector2d(w, 0), at + Eigen::Vector2d(w, h),
                      at + Eigen::Vector2d(0, h)};
  ring.is_outer = is_outer;
  if (!is_outer) std::reverse(ring.vertices_mm.begin(), ring.vertices_mm.end());
  return ring;
}

/// A rectangle with its four corners cut by 45° chamfers of leg c, counter-clockwise.
inline Ring chamferedRectangle(double w, double h, double c) {
  Ring ring;
  ring.vertices_mm = {{c, 0},     {w - c, 0}, {w, c},     {w, h - c},
                      {w - c, h}, {c, h},     {0, h - c}, {0, c}};
  return ring;
}

/// Grid points at `spacing` over [x0, x1] × [y0, y1] that `keep` accepts, each moved by
/// a seeded uniform jitter of ±jitter (so no four points are exactly cocircular).
inline std::vector<Eigen::Vector2d> gridPoints(double x0, double y0, double x1, double y1,
                                               double spacing, double jitter, std::uint64_t seed,
                                               const std::function<bool(double, double)>& keep) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> shake(-jitter, jitter);
  std::vector<Eigen::Vector2d> points;
  for (double y = y0; y <= y1 + 1e-9; y += spacing) {
    for (double x = x0; x <= x1 + 1e-9; x += spacing) {
      if (!keep(x, y)) continue;
      // Reflected at the sides rather than clamped: clamping would stack points exactly on
      // the outline.
      const auto inside = [](double v, double d, double lo, double hi) {
        return v + d < lo || v + d > hi ? v - d : v + d;
      };
      const Eigen::Vector2d p(inside(x, shake(rng), x0, x1), inside(y, shake(rng), y0, y1));
      points.push_back(p);
    }
  }
  return points;
}

/// A filled w × h rectangle from the origin.
inline std::vector<Eigen::Vector2d> filledRectangle(double w, double h, double spacing,
                                                    double jitter, std::uint64_t seed) {
  return gridPoints(0, 0, w, h, spacing, jitter, seed, [](double, double) { return true; });
}

/// A rectangular ring: the w × h rectangle less its inner part `wall` in from each side.
inline std::vector<Eigen::Vector2d> rectangularRing(double w, double h, double wall, double spacing,
                                                    double jitter, std::uint64_t seed) {
  return gridPoints(0, 0, w, h, spacing, jitter, seed, [=](double x, double y) {
    return x < wall || x > w - wall || y < wall || y > h - wall;
  });
}

/// Distance from p to the nearest edge of any ring (brute force).
inline double distanceToRings(const Eigen::Vector2d& p, const std::vector<Ring>& rings) {
  double best = std::numeric_limits<double>::infinity();
  for (const Ring& ring : rings) {
    const auto& v = ring.vertices_mm;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Eigen::Vector2d a = v[i];
      const Eigen::Vector2d ab = v[(i + 1) % v.size()] - a;
      const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * ab - p).norm());
    }
  }
  return best;
}

}  // namespace towerscan::engine::fixtures
