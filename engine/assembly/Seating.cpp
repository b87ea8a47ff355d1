// Virtual seating (issue 13). Neither paper seats segments scanned apart; what is done here:
// - The contact frames put N+1's lower face plane on N's upper face plane, normals opposed
//   as outward normals (so equal as the "up the axis" normals the analysis stores).
// - In-plane, the crew's rule: 2-D least squares of the corners (closed form), the corner
//   centroid and long sides, or the minimax of the corner offsets (the smallest enclosing
//   circle of the offsets over a bracketed 1-D search in the turn).
// - Contact: N+1 rests on the upper convex hull of the combined height field on the facet
//   above its centroid; CGAL's convex_hull_3 (exact predicates) finds the hull.
// - Correspondence: the candidate turns are scored by how much of each face's outline (its
//   sample, which holds the walls and ribs) has steel of the other face within a radius.
#include "engine/assembly/Seating.h"

#include "engine/assembly/HeightPlane.h"

#include "engine/core/Error.h"
#include "engine/corners/CornerTypes.h"
#include "engine/spatial/KdTree.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <tuple>

namespace towerscan::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Vector2d centroid(const std::array<Eigen::Vector2d, 4>& p) {
  return 0.25 * (p[0] + p[1] + p[2] + p[3]);
}

// Direction of the two long sides (bottom_left→bottom_right and top_left→top_right), summed.
Eigen::Vector2d longSides(const std::array<Eigen::Vector2d, 4>& p) {
  return (p[1] - p[0]) + (p[2] - p[3]);
}

Rigid2d leastSquares(const std::array<Eigen::Vector2d, 4>& next,
                     const std::array<Eigen::Vector2d, 4>& base) {
  const Eigen::Vector2d cn = centroid(next);
  const Eigen::Vector2d cb = centroid(base);
  double s = 0.0;
  double c = 0.0;
  for (std::size_t j = 0; j < 4; ++j) {
    const Eigen::Vector2d p = next[j] - cn;
    const Eigen::Vector2d q = base[j] - cb;
    c += p.dot(q);
    s += p.x() * q.y() - p.y() * q.x();
  }
  Rigid2d out;
  out.angle_rad = std::atan2(s, c);
  out.shift_mm = cb - out.rotation() * cn;
  return out;
}

struct Circle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = std::numeric_limits<double>::infinity();
};

bool encloses(const Circle& c, const std::array<Eigen::Vector2d, 4>& p) {
  const double slack = 1e-9 * (1.0 + c.radius);
  return std::all_of(p.begin(), p.end(), [&](const Eigen::Vector2d& v) {
    return (v - c.centre).norm() <= c.radius + slack;
  });
}

// The smallest circle holding four points: it passes through two of them (a diameter) or
// three (the circumcircle), so trying all ten is exact.
Circle smallestEnclosingCircle(const std::array<Eigen::Vector2d, 4>& p) {
  Circle best;
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = i + 1; j < 4; ++j) {
      const Circle c{0.5 * (p[i] + p[j]), 0.5 * (p[i] - p[j]).norm()};
      if (c.radius < best.radius && encloses(c, p)) best = c;
      for (std::size_t k = j + 1; k < 4; ++k) {
        const Eigen::Vector2d a = p[j] - p[i];
        const Eigen::Vector2d b = p[k] - p[i];
        const double d = 2.0 * (a.x() * b.y() - a.y() * b.x());
        if (std::abs(d) < 1e-12) continue;
        const Eigen::Vector2d o((b.y() * a.squaredNorm() - a.y() * b.squaredNorm()) / d,
                                (a.x() * b.squaredNorm() - b.x() * a.squaredNorm()) / d);
        const Circle cc{p[i] + o, o.norm()};
        if (cc.radius < best.radius && encloses(cc, p)) best = cc;
      }
    }
  }
  return best;
}

Circle offsetsCircle(const std::array<Eigen::Vector2d, 4>& next,
                     const std::array<Eigen::Vector2d, 4>& base, double angle) {
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(angle).toRotationMatrix();
  std::array<Eigen::Vector2d, 4> offsets;
  for (std::size_t j = 0; j < 4; ++j) offsets[j] = base[j] - r * next[j];
  return smallestEnclosingCircle(offsets);
}

Rigid2d minimax(const std::array<Eigen::Vector2d, 4>& next,
                const std::array<Eigen::Vector2d, 4>& base) {
  const Rigid2d start = leastSquares(next, base);
  const double f0 = offsetsCircle(next, base, start.angle_rad).radius;
  double span = 0.0;
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = i + 1; j < 4; ++j) span = std::max(span, (next[i] - next[j]).norm());
  if (!(span > 0.0)) return start;
  // A turn by δ moves two corners span·δ apart; beyond 4·f0/span no shift keeps every offset
  // under f0, so the optimum lies within that bracket.
  const double half = 4.0 * f0 / span + 1e-12;
  const auto radius = [&](double a) { return offsetsCircle(next, base, a).radius; };
  constexpr int kSteps = 400;
  double best_a = start.angle_rad;
  double best_f = f0;
  for (int s = 0; s <= kSteps; ++s) {
    const double a = start.angle_rad - half + 2.0 * half * s / kSteps;
    const double f = radius(a);
    if (f < best_f) {
      best_f = f;
      best_a = a;
    }
  }
  // Golden section within one step either side: the radius is unimodal at that scale.
  double lo = best_a - 2.0 * half / kSteps;
  double hi = best_a + 2.0 * half / kSteps;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 60; ++it) {
    const double a = hi - g * (hi - lo);
    const double b = lo + g * (hi - lo);
    if (radius(a) < radius(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  const double a = 0.5 * (lo + hi);
  Rigid2d out;
  out.angle_rad = radius(a) < best_f ? a : best_a;
  const Circle c = offsetsCircle(next, base, out.angle_rad);
  out.shift_mm = c.centre;
  return out;
}

// Least-squares plane z = s·(x, y) + o, and its largest residual.
std::tuple<Eigen::Vector2d, double, double> fitPlane(const std::vector<Eigen::Vector3d>& pts) {
  const Eigen::Vector3d x = fitHeightPlane(pts);
  double worst = 0.0;
  for (const auto& p : pts)
    worst = std::max(worst, std::abs(x.x() * p.x() + x.y() * p.y() + x.z() - p.z()));
  return {x.head<2>(), x.z(), worst};
}

}  // namespace

SeatFrame SeatFrame::of(const FaceAnalysis& face) {
  const Eigen::Vector3d n = face.plane.normal.normalized();
  Eigen::Vector3d x = face.frame.x_axis - face.frame.x_axis.dot(n) * n;
  if (!(x.norm() > 1e-6)) throw Error("assembly", "a face's plan x axis lies along its normal");
  x.normalize();
  SeatFrame out;
  out.origin_mm = face.frame.origin_mm - face.plane.signedDistance(face.frame.origin_mm) * n;
  out.axes.col(0) = x;
  out.axes.col(1) = n.cross(x);
  out.axes.col(2) = n;
  return out;
}

Eigen::Vector2d SeatFrame::planToSeat(const FaceAnalysis& face,
                                      const Eigen::Vector2d& plan_mm) const {
  return toSeat(liftToPlane(face.frame, face.plane, plan_mm)).head<2>();
}

Eigen::Vector2d SeatFrame::seatToPlan(const FaceAnalysis& face,
                                      const Eigen::Vector2d& seat_mm) const {
  return face.frame.toPlan(toScan(Eigen::Vector3d(seat_mm.x(), seat_mm.y(), 0.0)));
}

Rigid2d placeInPlane(const std::array<Eigen::Vector2d, 4>& next,
                     const std::array<Eigen::Vector2d, 4>& base, SeatingRule rule) {
  switch (rule) {
    case SeatingRule::LeastSquaresCorners:
      return leastSquares(next, base);
    case SeatingRule::CentroidLongSides: {
      const Eigen::Vector2d un = longSides(next);
      const Eigen::Vector2d ub = longSides(base);
      Rigid2d out;
      out.angle_rad = std::atan2(ub.y(), ub.x()) - std::atan2(un.y(), un.x());
      out.shift_mm = centroid(base) - out.rotation() * centroid(next);
      return out;
    }
    case SeatingRule::MinimaxCorners:
      return minimax(next, base);
  }
  throw Error("assembly", "unknown seating rule");
}

SupportFacet supportFacet(const std::vector<Eigen::Vector3d>& points,
                          const Eigen::Vector2d& centre) {
  if (points.size() < 3)
    throw Error("assembly", "the two faces share " + std::to_string(points.size()) +
                                " grid cells of steel; at least 3 are needed to seat N+1");
  const auto [slope, offset, worst] = fitPlane(points);
  double scale = 0.0;
  for (const auto& p : points) scale = std::max(scale, std::abs(p.z()));
  SupportFacet best;
  double best_value = -std::numeric_limits<double>::infinity();
  if (worst <= 1e-9 * (1.0 + scale)) {
    // A plane field (an exact hand-built face): every point touches; the hull is flat.
    best.slope = slope;
    best.offset_mm = offset;
    best.cells = {0, points.size() / 2, points.size() - 1};
    best_value = best.at(centre);
  } else {
    using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
    using Point = Kernel::Point_3;
    std::vector<Point> cgal_points;
    std::map<std::tuple<double, double, double>, std::size_t> index;
    cgal_points.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      cgal_points.emplace_back(points[i].x(), points[i].y(), points[i].z());
      index.emplace(std::tuple{points[i].x(), points[i].y(), points[i].z()}, i);
    }
    CGAL::Surface_mesh<Point> hull;
    CGAL::convex_hull_3(cgal_points.begin(), cgal_points.end(), hull);
    for (const auto f : hull.faces()) {
      std::array<Eigen::Vector3d, 3> v;
      std::array<std::size_t, 3> ids{};
      std::size_t k = 0;
      for (const auto vd : CGAL::vertices_around_face(hull.halfedge(f), hull)) {
        if (k == 3) break;
        const Point& p = hull.point(vd);
        v[k] = {p.x(), p.y(), p.z()};
        ids[k] = index.at(std::tuple{p.x(), p.y(), p.z()});
        ++k;
      }
      if (k != 3) continue;
      const Eigen::Vector3d normal = (v[1] - v[0]).cross(v[2] - v[0]);
      if (!(normal.z() > 0.0)) continue;
      // Barycentric coordinates of the centre in the facet's plan triangle.
      const Eigen::Vector2d a = v[0].head<2>();
      const Eigen::Vector2d e1 = v[1].head<2>() - a;
      const Eigen::Vector2d e2 = v[2].head<2>() - a;
      const double det = e1.x() * e2.y() - e1.y() * e2.x();
      if (!(std::abs(det) > 0.0)) continue;
      const Eigen::Vector2d r = centre - a;
      const double l1 = (r.x() * e2.y() - r.y() * e2.x()) / det;
      const double l2 = (e1.x() * r.y() - e1.y() * r.x()) / det;
      constexpr double kEdge = -1e-9;
      if (l1 < kEdge || l2 < kEdge || 1.0 - l1 - l2 < kEdge) continue;
      const double value = v[0].z() + l1 * (v[1].z() - v[0].z()) + l2 * (v[2].z() - v[0].z());
      if (value <= best_value) continue;
      best_value = value;
      best.slope = {-normal.x() / normal.z(), -normal.y() / normal.z()};
      best.offset_mm = v[0].z() - best.slope.dot(a);
      best.cells = ids;
    }
  }
  if (!std::isfinite(best_value)) {
    throw Error("assembly",
                "N+1's centroid does not lie over the steel the two faces share: it cannot rest "
                "on N (the faces overlap too little)");
  }
  return best;
}

CornerName pairedCorner(CornerName base, double turn_deg) {
  const int k = static_cast<int>(std::lround(turn_deg / 90.0));
  const int i = ((static_cast<int>(base) - k) % 4 + 4) % 4;
  return static_cast<CornerName>(i);
}

OrientationResult chooseOrientation(const OrientationFace& base, const OrientationFace& next,
                                    const OrientationParams& params) {
  const auto size = [](const std::array<Eigen::Vector2d, 4>& c) {
    const double l = 0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm());
    const double w = 0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm());
    return std::abs(l - w) / std::max(l, w);
  };
  const bool square = size(base.corners_mm) < params.square_tolerance &&
                      size(next.corners_mm) < params.square_tolerance;
  std::vector<double> turns =
      square ? std::vector<double>{0, 90, 180, 270} : std::vector<double>{0, 180};

  OrientationResult out;
  const bool outlines = !base.outline_mm.empty() && !next.outline_mm.empty();
  std::optional<KdTree2d> base_tree;
  std::optional<KdTree2d> next_tree;
  if (outlines) {
    base_tree.emplace(base.outline_mm);
    next_tree.emplace(next.outline_mm);
  } else {
    out.warnings.push_back(
        "orientation: the faces carry no outline points; the turn is chosen from the four "
        "corners alone");
  }
  for (const double turn : turns) {
    OrientationCandidate cand;
    cand.turn_deg = turn;
    std::array<Eigen::Vector2d, 4> renamed;
    for (const CornerName name : kCornerNames)
      renamed[static_cast<std::size_t>(name)] =
          next.corners_mm[static_cast<std::size_t>(pairedCorner(name, turn))];
    cand.placement = leastSquares(renamed, base.corners_mm);
    double ss = 0.0;
    for (std::size_t j = 0; j < 4; ++j)
      ss += (cand.placement.apply(renamed[j]) - base.corners_mm[j]).squaredNorm();
    cand.corner_rms_mm = std::sqrt(ss / 4.0);
    if (outlines) {
      const auto coverage = [&](const std::vector<Eigen::Vector2d>& from, const KdTree2d& onto,
                                const auto& move) {
        std::size_t hit = 0;
        for (const auto& p : from)
          if (onto.nearest(move(p)).distance_mm <= params.match_radius_mm) ++hit;
        return static_cast<double>(hit) / static_cast<double>(from.size());
      };
      const double c1 = coverage(next.outline_mm, *base_tree,
                                 [&](const Eigen::Vector2d& p) { return cand.placement.apply(p); });
      const double c2 = coverage(base.outline_mm, *next_tree, [&](const Eigen::Vector2d& q) {
        return cand.placement.inverse(q);
      });
      cand.score = 0.5 * (c1 + c2);
      cand.score_sigma =
          0.5 * std::sqrt(c1 * (1.0 - c1) / static_cast<double>(next.outline_mm.size()) +
                          c2 * (1.0 - c2) / static_cast<double>(base.outline_mm.size()));
    } else {
      cand.score = -cand.corner_rms_mm;
    }
    out.candidates.push_back(cand);
  }

  std::vector<std::size_t> order(out.candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return out.candidates[a].score > out.candidates[b].score;
  });
  const auto& best = out.candidates[order[0]];
  const auto& second = out.candidates[order[1]];
  const double diff = best.score - second.score;
  const double sigma = std::hypot(best.score_sigma, second.score_sigma);
  out.margin =
      sigma > 0.0 ? diff / sigma : (diff > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
  const double min_diff = outlines ? params.min_score_difference : 0.0;
  out.ambiguous = out.margin < params.min_margin || diff <= min_diff;
  out.chosen = order[0];

  std::optional<std::size_t> by_hint;
  if (base.design_x && next.design_x) {
    double best_angle = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < out.candidates.size(); ++i) {
      const Eigen::Vector2d moved = out.candidates[i].placement.rotation() * *next.design_x;
      const double angle =
          std::acos(std::clamp(moved.normalized().dot(base.design_x->normalized()), -1.0, 1.0));
      if (angle < best_angle) {
        best_angle = angle;
        by_hint = i;
      }
    }
    if (best_angle > params.hint_tolerance_deg * kDeg) {
      out.warnings.push_back("orientation: the design x hints of the two scans are " +
                             std::to_string(static_cast<int>(std::lround(best_angle / kDeg))) +
                             "° from every candidate turn; check the hints");
    }
  } else if (base.design_x || next.design_x) {
    out.warnings.push_back(
        "orientation: a design x hint was given for one scan only; both are needed to use it");
  }
  if (out.ambiguous) {
    if (by_hint) {
      out.chosen = *by_hint;
      out.hint_used = true;
    } else {
      out.warnings.push_back(
          "orientation: the candidate turns fit alike within the noise (the section is "
          "symmetric); the corner names may not correspond: give each scan's design x direction");
    }
  } else if (by_hint && *by_hint != out.chosen) {
    out.warnings.push_back("orientation: the design x hints point to a turn of " +
                           std::to_string(static_cast<int>(out.candidates[*by_hint].turn_deg)) +
                           "°, the geometry clearly to " +
                           std::to_string(static_cast<int>(out.candidates[out.chosen].turn_deg)) +
                           "°; the geometry is used");
  }
  return out;
}

}  // namespace towerscan::engine
