// The seated truth (issue 13, docs/SYNTH.md "Seated truth"): N+1 set on N as in erection,
// computed from the exact geometry, independent of anything the engine estimates.
//
// The rule: N+1's lower end plane is laid on N's upper end plane; in that plane the four
// outer corners are fitted by 2-D least squares (shift and turn about the face normal).
// Each face deviates from its end plane by its warp (out of its segment); with
// d = h_N + h_N+1 (N's deviation up, N+1's down) N+1 rests under its own weight on the upper
// convex hull of d over the steel both faces share, on the hull facet above N+1's section
// centroid: the supporting plane that is lowest there. Where the centroid lies on a hull
// edge or vertex the body would rock; the candidate facets are then averaged (the balanced
// position), and SeatedTruth::rocking says so.

#include "engine/synth/SynthInternal.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace towerscan::engine::synth {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;

/// Lattice step of the samples of the shared steel, mm.
constexpr double kSampleStepMm = 5.0;

/// A face's frame in the design frame, corners named as designed: x along design x.
Eigen::Isometry3d designFaceFrame(const Segment& g, const EndPlane& e) {
  const Vec3 z = e.upNormal();
  const Vec3 x = (Vec3::UnitX() - Vec3::UnitX().dot(z) * z).normalized();
  Vec3 origin = Vec3::Zero();
  for (const auto& q : g.quad) origin += 0.25 * g.on(e, q);
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.linear().col(0) = x;
  frame.linear().col(1) = z.cross(x);
  frame.linear().col(2) = z;
  frame.translation() = origin;
  return frame;
}

struct SteelIndex {
  std::vector<PlanQuad> quads;
  std::vector<std::pair<Vec2, Vec2>> boxes;

  explicit SteelIndex(const Section& s) : quads(s.steel) {
    for (const auto& q : quads) {
      Vec2 lo = q[0];
      Vec2 hi = q[0];
      for (const auto& v : q) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      boxes.emplace_back(lo, hi);
    }
  }
  /// Index of the first steel quad holding q, or -1.
  [[nodiscard]] int find(const Vec2& q, std::size_t end) const {
    for (std::size_t i = 0; i < end; ++i) {
      const auto& [lo, hi] = boxes[i];
      if (q.x() < lo.x() || q.y() < lo.y() || q.x() > hi.x() || q.y() > hi.y()) continue;
      if (insideConvex({quads[i].begin(), quads[i].end()}, q)) return static_cast<int>(i);
    }
    return -1;
  }
  [[nodiscard]] bool contains(const Vec2& q) const { return find(q, quads.size()) >= 0; }
};

double quadArea(const PlanQuad& q) {
  double twice = 0.0;
  for (std::size_t i = 0; i < 4; ++i) twice += cross2(q[i], q[(i + 1) % 4]);
  return 0.5 * twice;
}

Vec2 quadCentroid(const PlanQuad& q) {
  // Two triangles (0, 1, 2) and (0, 2, 3).
  const double a1 = 0.5 * cross2(q[1] - q[0], q[2] - q[0]);
  const double a2 = 0.5 * cross2(q[2] - q[0], q[3] - q[0]);
  return (a1 * (q[0] + q[1] + q[2]) / 3.0 + a2 * (q[0] + q[2] + q[3]) / 3.0) / (a1 + a2);
}

/// 2-D least-squares rigid fit b ≈ R(turn) a + shift.
std::pair<double, Vec2> fitRigid2d(const std::array<Vec2, 4>& a, const std::array<Vec2, 4>& b) {
  Vec2 ma = Vec2::Zero();
  Vec2 mb = Vec2::Zero();
  for (std::size_t k = 0; k < 4; ++k) {
    ma += 0.25 * a[k];
    mb += 0.25 * b[k];
  }
  double sin_sum = 0.0;
  double cos_sum = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    sin_sum += cross2(a[k] - ma, b[k] - mb);
    cos_sum += (a[k] - ma).dot(b[k] - mb);
  }
  const double turn = std::atan2(sin_sum, cos_sum);
  return {turn, mb - Eigen::Rotation2Dd(turn) * ma};
}

/// A plane height = c + a·u + b·v over N's face plan.
struct RestPlane {
  double c = 0.0;
  double a = 0.0;
  double b = 0.0;
  bool rocking = false;
  /// Plan distance from the centre to the nearest edge of the facet it lies on, mm.
  double margin_mm = 0.0;
};

double distanceToSegment(const Vec2& q, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((q - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
  return (a + t * ab - q).norm();
}

/// The lowest supporting plane of the points (u, v, d) above `centre`.
RestPlane restPlane(const std::vector<Vec3>& points, const Vec2& centre) {
  RestPlane rest;
  if (points.empty()) return rest;
  // A flat field (no warp): the hull is a polygon, the plane the least-squares one.
  Eigen::MatrixXd design(static_cast<Eigen::Index>(points.size()), 3);
  Eigen::VectorXd height(static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    design.row(row) << 1.0, points[i].x() - centre.x(), points[i].y() - centre.y();
    height(row) = points[i].z();
  }
  const Eigen::Vector3d fit = design.colPivHouseholderQr().solve(height);
  if ((design * fit - height).cwiseAbs().maxCoeff() < 1e-9) {
    rest.margin_mm = std::numeric_limits<double>::infinity();
    rest.a = fit(1);
    rest.b = fit(2);
    rest.c = fit(0) - rest.a * centre.x() - rest.b * centre.y();
    return rest;
  }
  std::vector<Kernel::Point_3> input;
  input.reserve(points.size());
  for (const auto& q : points) input.emplace_back(q.x(), q.y(), q.z());
  Mesh hull;
  CGAL::convex_hull_3(input.begin(), input.end(), hull);
  std::vector<RestPlane> candidates;
  for (const auto face : hull.faces()) {
    std::array<Vec3, 3> v;
    std::size_t k = 0;
    for (const auto vertex : hull.vertices_around_face(hull.halfedge(face))) {
      if (k < 3) {
        const auto& p = hull.point(vertex);
        v[k] = Vec3(p.x(), p.y(), p.z());
      }
      ++k;
    }
    if (k != 3) continue;
    const Vec3 normal = (v[1] - v[0]).cross(v[2] - v[0]);
    if (!(normal.z() > 1e-12 * normal.norm())) continue;  // not an upper facet
    // Barycentric coordinates of the centre in the facet's plan projection.
    const Vec2 p0 = v[0].head<2>();
    const double area = cross2(v[1].head<2>() - p0, v[2].head<2>() - p0);
    const double l1 = cross2(centre - p0, v[2].head<2>() - p0) / area;
    const double l2 = cross2(v[1].head<2>() - p0, centre - p0) / area;
    constexpr double kEdge = 1e-9;
    if (l1 < -kEdge || l2 < -kEdge || l1 + l2 > 1.0 + kEdge) continue;
    RestPlane plane;
    plane.a = -normal.x() / normal.z();
    plane.b = -normal.y() / normal.z();
    plane.c = v[0].z() - plane.a * v[0].x() - plane.b * v[0].y();
    plane.margin_mm = std::min({distanceToSegment(centre, p0, v[1].head<2>()),
                                distanceToSegment(centre, v[1].head<2>(), v[2].head<2>()),
                                distanceToSegment(centre, v[2].head<2>(), p0)});
    candidates.push_back(plane);
  }
  if (candidates.empty()) return rest;
  rest.margin_mm = 1e300;
  for (const auto& c : candidates) {
    rest.margin_mm = std::min(rest.margin_mm, c.margin_mm);
    rest.a += c.a / static_cast<double>(candidates.size());
    rest.b += c.b / static_cast<double>(candidates.size());
    rest.c += c.c / static_cast<double>(candidates.size());
    rest.rocking = rest.rocking || std::abs(c.a - candidates[0].a) > 1e-12 ||
                   std::abs(c.b - candidates[0].b) > 1e-12;
  }
  return rest;
}

struct Sample {
  Vec2 plan;  ///< N's face plan (design naming)
  double h_upper = 0.0;
  double area_mm2 = 0.0;  ///< the steel it stands for: its quad's area over its samples
};

}  // namespace

double warpAt(const Vec2& q, double amplitude_mm, const SynthParams& p) {
  return amplitude_mm * (2.0 * q.x() / p.length_mm) * (2.0 * q.y() / p.width_mm);
}

SeatedTruth seatPair(const Segment& n, const Segment& next, const SynthParams& p,
                     const Eigen::Isometry3d& upper_to_scan, const Eigen::Isometry3d& lower_to_scan,
                     bool flip_upper, bool flip_lower) {
  SeatedTruth truth;
  truth.cell_mm = p.gap_cell_mm;
  truth.contact_gap_mm = p.contact_gap_mm;
  const Eigen::Isometry3d frame_n = designFaceFrame(n, n.upper);
  const Eigen::Isometry3d frame_next = designFaceFrame(next, next.lower);
  const Eigen::Isometry3d align = frame_n * frame_next.inverse();
  auto planOfN = [&](const Vec3& design) -> Vec2 { return (frame_n.inverse() * design).head<2>(); };

  // In-plane: the corners of N+1 (its plane laid on N's) fitted to N's.
  std::array<Vec2, 4> from{};
  std::array<Vec2, 4> to{};
  for (std::size_t k = 0; k < 4; ++k) {
    from[k] = planOfN(align * next.on(next.lower, next.quad[k]));
    to[k] = planOfN(n.on(n.upper, n.quad[k]));
  }
  const auto [turn, shift] = fitRigid2d(from, to);
  truth.fit_turn_deg = turn * 180.0 / kPi;
  truth.fit_shift_mm = shift;
  Eigen::Isometry3d in_plane = Eigen::Isometry3d::Identity();
  in_plane.linear() = Eigen::AngleAxisd(turn, Vec3::UnitZ()).toRotationMatrix();
  in_plane.translation() = Vec3(shift.x(), shift.y(), 0.0);
  const Eigen::Isometry3d flat = frame_n * in_plane * frame_n.inverse() * align;
  const Eigen::Isometry3d flat_inverse = flat.inverse();

  // N+1's section coordinates of a point of N's face plan, and its warp there.
  const SteelIndex steel_next(next.section);
  auto nextPlanOf = [&](const Vec2& plan) {
    return next.planOf(flat_inverse * (frame_n * Vec3(plan.x(), plan.y(), 0.0)));
  };

  // Samples of N's steel on a lattice, kept where N+1's steel lies on them.
  const SteelIndex steel_n(n.section);
  std::vector<Sample> samples;
  std::vector<Vec3> field;
  for (std::size_t i = 0; i < steel_n.quads.size(); ++i) {
    const std::size_t first = samples.size();
    std::size_t in_quad = 0;
    const auto& [lo, hi] = steel_n.boxes[i];
    for (double x = (std::floor(lo.x() / kSampleStepMm) + 0.5) * kSampleStepMm; x < hi.x();
         x += kSampleStepMm) {
      for (double y = (std::floor(lo.y() / kSampleStepMm) + 0.5) * kSampleStepMm; y < hi.y();
           y += kSampleStepMm) {
        const Vec2 q(x, y);
        if (steel_n.find(q, i + 1) != static_cast<int>(i)) continue;
        ++in_quad;
        const Vec2 plan = planOfN(n.on(n.upper, q));
        const Vec2 q_next = nextPlanOf(plan);
        if (!steel_next.contains(q_next)) continue;
        const double h_upper = warpAt(q, p.upper_face_warp_mm, p);
        samples.push_back({plan, h_upper, 0.0});
        field.emplace_back(plan.x(), plan.y(), h_upper + warpAt(q_next, p.lower_face_warp_mm, p));
      }
    }
    // A lattice quantises narrow steel (a 24 mm rib holds 4 or 5 columns): weight by area.
    const double area = std::abs(quadArea(steel_n.quads[i])) /
                        static_cast<double>(std::max<std::size_t>(in_quad, 1));
    for (std::size_t k = first; k < samples.size(); ++k) samples[k].area_mm2 = area;
  }

  // N+1's section centroid, in N's face plan.
  double area = 0.0;
  Vec2 centroid = Vec2::Zero();
  for (const auto& quad : next.section.steel) {
    const double a = std::abs(quadArea(quad));
    area += a;
    centroid += a * quadCentroid(quad);
  }
  centroid /= area;
  truth.centroid_plan_mm = planOfN(flat * next.on(next.lower, centroid));

  const RestPlane rest = restPlane(field, truth.centroid_plan_mm);
  truth.rocking = rest.rocking;
  truth.rest_margin_mm = rest.margin_mm;
  truth.rest_slope = Vec2(rest.a, rest.b);
  const Vec2& c0 = truth.centroid_plan_mm;
  truth.rest_height_mm = rest.c + rest.a * c0.x() + rest.b * c0.y();
  // Tilt the laid plane onto the resting plane about the centroid.
  Eigen::Isometry3d tilt = Eigen::Isometry3d::Identity();
  const Vec3 centre(c0.x(), c0.y(), 0.0);
  tilt.translate(centre + Vec3(0.0, 0.0, truth.rest_height_mm));
  tilt.rotate(Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), Vec3(-rest.a, -rest.b, 1.0)));
  tilt.translate(-centre);
  const Eigen::Isometry3d seat = frame_n * tilt * frame_n.inverse() * flat;
  truth.lower_to_upper = upper_to_scan * seat * lower_to_scan.inverse();

  // The gap along N's face normal between N's face and N+1's seated face, per sample.
  struct CellSum {
    double gap_area = 0.0;
    double area = 0.0;
  };
  std::map<std::pair<long, long>, CellSum> cells;
  for (const Sample& s : samples) {
    Vec2 laid = s.plan;  // where N+1's point lay before the tilt
    Vec3 seated = Vec3::Zero();
    for (int iteration = 0; iteration < 3; ++iteration) {
      const double h_next = warpAt(nextPlanOf(laid), p.lower_face_warp_mm, p);
      seated = tilt * Vec3(laid.x(), laid.y(), -h_next);
      laid += s.plan - seated.head<2>();
    }
    const double gap = seated.z() - s.h_upper;
    const std::pair<long, long> key(static_cast<long>(std::floor(s.plan.x() / p.gap_cell_mm)),
                                    static_cast<long>(std::floor(s.plan.y() / p.gap_cell_mm)));
    auto& cell = cells[key];
    cell.gap_area += gap * s.area_mm2;
    cell.area += s.area_mm2;
  }
  const double sign = flip_upper ? -1.0 : 1.0;  // N's truth frame turns x and y when flipped
  double touching = 0.0;
  double overlap = 0.0;
  std::size_t touching_cells = 0;
  truth.min_gap_mm = 1e300;
  truth.max_gap_mm = -1e300;
  for (const auto& [key, sum] : cells) {
    GapCellTruth cell;
    cell.centre_plan_mm = sign * Vec2((static_cast<double>(key.first) + 0.5) * p.gap_cell_mm,
                                      (static_cast<double>(key.second) + 0.5) * p.gap_cell_mm);
    cell.gap_mm = sum.gap_area / sum.area;
    cell.overlap_mm2 = sum.area;
    overlap += cell.overlap_mm2;
    if (cell.gap_mm <= p.contact_gap_mm) {
      touching += cell.overlap_mm2;
      ++touching_cells;
    }
    truth.min_gap_mm = std::min(truth.min_gap_mm, cell.gap_mm);
    truth.max_gap_mm = std::max(truth.max_gap_mm, cell.gap_mm);
    truth.cells.push_back(cell);
  }
  if (!truth.cells.empty()) {
    truth.contact_ratio = touching / overlap;
    truth.contact_ratio_cells =
        static_cast<double>(touching_cells) / static_cast<double>(truth.cells.size());
  } else {
    truth.min_gap_mm = truth.max_gap_mm = 0.0;
  }

  // Corners, by N's names; the same design corner on N+1.
  const Eigen::Matrix3d n_axes = frame_n.linear();
  for (std::size_t c = 0; c < 4; ++c) {
    const std::size_t k = flip_upper ? (c + 2) % 4 : c;
    SeatedCornerTruth& e = truth.corners[c];
    e.corner = kCornerNames[c];
    e.lower_corner = kCornerNames[flip_lower ? (k + 2) % 4 : k];
    const Vec3 delta = seat * next.on(next.lower, next.quad[k]) - n.on(n.upper, n.quad[k]);
    const Vec3 local = n_axes.transpose() * delta;
    e.delta_mm = upper_to_scan.linear() * delta;
    e.in_plane_mm = sign * local.head<2>();
    e.in_plane_error_mm = e.in_plane_mm.norm();
    e.gap_mm = local.z();
    e.error_mm = delta.norm();
    truth.max_in_plane_error_mm = std::max(truth.max_in_plane_error_mm, e.in_plane_error_mm);
  }

  // Lean: N+1's seated axis against N's.
  const Vec3 axis_n = n.axis().normalized();
  const Vec3 axis_next = seat.linear() * next.axis().normalized();
  const Vec3 across = axis_next - axis_next.dot(axis_n) * axis_n;
  truth.lean_mrad = 1e3 * std::atan2(axis_n.cross(axis_next).norm(), axis_n.dot(axis_next));
  const double height =
      (next.on(next.upper, Vec2::Zero()) - next.on(next.lower, Vec2::Zero())).norm();
  truth.lean_mm_at_top = height * std::sin(truth.lean_mrad * 1e-3);
  if (across.norm() > 1e-15) {
    truth.lean_direction_plan = sign * (n_axes.transpose() * across).head<2>().normalized();
  }
  return truth;
}

double stackTwistDeg(const Segment& n, const Segment& next) {
  const Eigen::Isometry3d frame_n = designFaceFrame(n, n.upper);
  std::array<Vec2, 4> from{};
  std::array<Vec2, 4> to{};
  for (std::size_t k = 0; k < 4; ++k) {
    from[k] = (frame_n.inverse() * next.on(next.lower, next.quad[k])).head<2>();
    to[k] = (frame_n.inverse() * n.on(n.upper, n.quad[k])).head<2>();
  }
  return -fitRigid2d(from, to).first * 180.0 / kPi;
}

}  // namespace towerscan::engine::synth
