// End-face extraction.
//
// The alpha-shape paper (shared/papers/improved-alpha-shape-tower-sections.txt), §2.3.2
// and §4.2: height statistics of the points (eq. 7), a candidate band at the top
// (eq. 8, and z ≥ z_max − Δz in §4.2), radius filtering of the candidates, then a
// least-squares plane (eq. 9) weighted ω = 1.5 in dense and 0.5 in sparse
// neighbourhoods. Generalised to the segment's own axis, since real scans are turned and
// tilted: the axis is the common direction of the side walls (planes from
// PlaneSegmentation on a subsample), heights are h = axis · p, and the top and bottom
// come from the walls' extent along the axis rather than from μ + 2σ (which lies
// above a box's top) or a raw maximum (which an outlier sets). Two guards keep the
// ground, supports and wall strips from passing as a face: the plane must be within a
// few degrees of perpendicular to the axis, and its slab must hold clearly more points
// than a slab just inside the segment (every horizontal plane cuts the walls; only a
// face adds a ring of points).

#include "engine/planes/EndFaces.h"

#include "engine/core/Error.h"
#include "engine/core/Format.h"
#include "engine/core/HugePages.h"
#include "engine/core/Statistics.h"
#include "engine/core/Stopwatch.h"
#include "engine/planes/EndFacesPoints.h"
#include "engine/planes/FaceSurface.h"
#include "engine/planes/OuterWallCheck.h"
#include "engine/planes/SegmentAxis.h"
#include "engine/planes/WallRefit.h"
#include "engine/spatial/KdTree.h"
#include "engine/spatial/Parallel.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <random>
#include <span>

namespace towerscan::engine {
namespace {

using faces_detail::axisOfWalls;
using faces_detail::dropIsolated;
using faces_detail::extentCentre;
using faces_detail::FaceSurface;
using faces_detail::fitFaceSurface;
using faces_detail::planesOf;
using faces_detail::PointMask;
using faces_detail::refitWalls;
using faces_detail::thinEvenly;
using faces_detail::wallHeights;

constexpr const char* kStage = "faces";
constexpr double kDeg = std::numbers::pi / 180.0;

// Evenly spaced indices 0..n−1, at most `limit` of them.
std::vector<std::uint32_t> evenSample(std::size_t n, std::size_t limit) {
  const std::size_t m = std::min(n, limit);
  std::vector<std::uint32_t> out(m);
  for (std::size_t k = 0; k < m; ++k) out[k] = static_cast<std::uint32_t>(k * n / m);
  return out;
}

// Outer side walls among the vertical planes. The walls of one direction (family) are
// the segment's only if their horizontal spread lies within the span of the other
// family's walls: a hall wall or a long fence reaches far beyond the section and is
// dropped, which in turn narrows the other family's span. Within, not its 2nd to 98th
// percentile: at least kWithinShare of its points, since clutter in line with an outer wall
// (a few per cent of its points, metres past the corner) must not cost the segment that wall. The
// outer walls are then the outermost planes of each family, provided no plate lies just behind them
// (an inner plate has the outer one 60 mm behind; an outer wall has only clutter there).
struct WallCandidate {
  std::size_t plane = 0;
  double offset_mm = 0.0;         // along the family direction, from the sample centre
  double t_lo = 0.0, t_hi = 0.0;  // spread along the other family's direction
  double h_lo = 0.0, h_hi = 0.0;  // spread along the axis
  std::vector<float> t_sorted;    // its points along the other family's direction
};

constexpr double kWithinShare = 0.9;

// The share of the candidate's points whose t lies in [lo, hi].
double shareWithin(const WallCandidate& c, double lo, double hi) {
  const auto& t = c.t_sorted;
  const auto first = std::lower_bound(t.begin(), t.end(), static_cast<float>(lo));
  const auto last = std::upper_bound(t.begin(), t.end(), static_cast<float>(hi));
  return static_cast<double>(std::max<std::ptrdiff_t>(0, last - first)) /
         static_cast<double>(std::max<std::size_t>(1, t.size()));
}

// Where the walls across a family end, widened by a margin: a box's outer walls meet the walls
// across them at the section's corners, so an outer wall lies within their reach, while a plate
// parallel to it but outside (clutter beside the segment, in plan within the section's span) lies
// beyond the end of every wall across it. Each one's ends: its 5th and 95th percentile, so that
// clutter in line with it (under kWithinShare's tenth of its points) does not lengthen it.
std::pair<double, double> reachAcross(const std::vector<WallCandidate>& across,
                                      const EndFaceParams& params) {
  double lo = 1e300, hi = -1e300;
  for (const auto& c : across) {
    const auto& t = c.t_sorted;
    if (t.empty()) continue;
    lo = std::min(lo, static_cast<double>(t[(t.size() - 1) / 20]));
    hi = std::max(hi, static_cast<double>(t[(t.size() - 1) * 19 / 20]));
  }
  const double margin = 0.1 * (hi - lo) + 10.0 * params.planes.distance_threshold_mm;
  return {lo - margin, hi + margin};
}

std::vector<DetectedPlane> outerWalls(const std::vector<DetectedPlane>& planes,
                                      const std::vector<std::size_t>& vertical,
                                      const Eigen::Vector3d& axis, const Cloud& sample,
                                      const EndFaceParams& params) {
  std::vector<DetectedPlane> walls;
  if (vertical.empty()) return walls;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < sample.size(); ++i) centre += sample.points[i].cast<double>();
  centre /= static_cast<double>(sample.size());  // local frame

  std::size_t heaviest = vertical.front();
  for (const auto k : vertical)
    if (planes[k].inliers.size() > planes[heaviest].inliers.size()) heaviest = k;
  Eigen::Vector3d u = planes[heaviest].plane.normal;
  u = (u - u.dot(axis) * axis).normalized();
  const std::array<Eigen::Vector3d, 2> dirs = {u, axis.cross(u).normalized()};
  const double cos_family = std::cos(10.0 * kDeg);

  std::array<std::vector<WallCandidate>, 2> family;
  for (int f = 0; f < 2; ++f) {
    const Eigen::Vector3d& dir = dirs[static_cast<std::size_t>(f)];
    const Eigen::Vector3d& other = dirs[static_cast<std::size_t>(1 - f)];
    std::size_t heaviest_in = 0;
    for (const auto k : vertical)
      if (std::abs(planes[k].plane.normal.dot(dir)) >= cos_family)
        heaviest_in = std::max(heaviest_in, planes[k].inliers.size());
    for (const auto k : vertical) {
      const auto& pl = planes[k];
      if (std::abs(pl.plane.normal.dot(dir)) < cos_family || pl.inliers.size() * 10 < heaviest_in)
        continue;
      std::vector<float> t, hh;
      for (const auto i : pl.inliers) {
        const Eigen::Vector3d d = sample.points[i].cast<double>() - centre;
        t.push_back(static_cast<float>(other.dot(d)));
        hh.push_back(static_cast<float>(axis.dot(d)));
      }
      WallCandidate c;
      c.plane = k;
      c.offset_mm = dir.dot(pl.plane.point_mm - sample.origin_mm - centre);
      c.t_lo = quantile(t, 0.02);
      c.t_hi = quantile(t, 0.98);
      c.h_lo = quantile(hh, 0.02);
      c.h_hi = quantile(std::move(hh), 0.98);
      std::sort(t.begin(), t.end());
      c.t_sorted = std::move(t);
      family[static_cast<std::size_t>(f)].push_back(c);
    }
  }
  const auto span = [](const std::vector<WallCandidate>& fam) {
    double lo = 1e300, hi = -1e300;
    for (const auto& c : fam) {
      lo = std::min(lo, c.offset_mm);
      hi = std::max(hi, c.offset_mm);
    }
    return std::pair{lo, hi};
  };
  for (int round = 0; round < 4; ++round) {
    bool changed = false;
    for (int f = 0; f < 2; ++f) {
      const auto& other = family[static_cast<std::size_t>(1 - f)];
      if (other.empty()) continue;
      const auto [lo, hi] = span(other);
      const double margin = 0.05 * (hi - lo) + 10.0 * params.planes.distance_threshold_mm;
      const auto [reach_lo, reach_hi] = reachAcross(other, params);
      auto& fam = family[static_cast<std::size_t>(f)];
      const std::size_t before = fam.size();
      std::vector<WallCandidate> kept;
      for (const auto& c : fam)
        if (shareWithin(c, lo - margin, hi + margin) >= kWithinShare && c.offset_mm >= reach_lo &&
            c.offset_mm <= reach_hi)
          kept.push_back(c);
      if (!kept.empty()) fam = std::move(kept);
      changed = changed || fam.size() != before;
    }
    if (!changed) break;
  }

  const double beyond_mm = 3.0 * params.planes.distance_threshold_mm;
  for (int f = 0; f < 2; ++f) {
    const auto& fam = family[static_cast<std::size_t>(f)];
    if (fam.empty()) continue;
    const Eigen::Vector3d& dir = dirs[static_cast<std::size_t>(f)];
    const Eigen::Vector3d& other = dirs[static_cast<std::size_t>(1 - f)];
    const auto [lo, hi] =
        std::minmax_element(fam.begin(), fam.end(),
                            [](const auto& a, const auto& b) { return a.offset_mm < b.offset_mm; });
    // Outward: away from the other family's walls' middle, or from the sample centre.
    double middle = 0.0;
    if (const auto& o = family[static_cast<std::size_t>(1 - f)]; !o.empty()) {
      double t_lo = 1e300, t_hi = -1e300;
      for (const auto& c : o) {
        t_lo = std::min(t_lo, c.t_lo);
        t_hi = std::max(t_hi, c.t_hi);
      }
      middle = 0.5 * (t_lo + t_hi);
    }
    if (lo != hi) middle = 0.5 * (lo->offset_mm + hi->offset_mm);
    std::vector<const WallCandidate*> picks = {&*hi};
    if (lo != hi) picks.push_back(&*lo);
    for (const auto* c : picks) {
      DetectedPlane wall = planes[c->plane];
      const double side = c->offset_mm >= middle ? 1.0 : -1.0;
      if (wall.plane.normal.dot(dir) * side < 0.0) wall.plane.normal = -wall.plane.normal;
      std::size_t behind = 0;
      for (std::size_t i = 0; i < sample.size(); ++i) {
        const double d = wall.plane.signedDistance(sample.world(i));
        if (!(d > beyond_mm && d < 10.0 * beyond_mm)) continue;
        const Eigen::Vector3d q = sample.points[i].cast<double>() - centre;
        const double t = other.dot(q), hq = axis.dot(q);
        behind += t > c->t_lo && t < c->t_hi && hq > c->h_lo && hq < c->h_hi;
      }
      // Nor may an end face reach beyond it: through a lying segment's open end the inner
      // plates are the outermost walls in view, with no plate behind them.
      const faces_detail::WallSpread spread{centre,  other,   axis,   c->t_lo,
                                            c->t_hi, c->h_lo, c->h_hi};
      if (4 * behind < wall.inliers.size() &&
          !faces_detail::facePointsBeyond(wall.plane, spread, sample, beyond_mm))
        walls.push_back(std::move(wall));
    }
  }
  return walls;
}

// The wall points' extent along the axis: the run of height bins that hold at least half
// the typical bin, so that a stray strip (ground along a wall's line) or supports flush
// with a wall below the face do not count.
std::optional<std::pair<double, double>> wallExtent(const std::vector<float>& h) {
  if (h.size() < 100) return std::nullopt;
  const auto [mn, mx] = std::minmax_element(h.begin(), h.end());
  const double lo = *mn;
  const double bin = std::max(10.0, (static_cast<double>(*mx) - lo) / 1e6);
  const auto bins = static_cast<std::size_t>((static_cast<double>(*mx) - lo) / bin) + 1;
  std::vector<std::size_t> count(bins, 0);
  for (const float v : h) ++count[static_cast<std::size_t>((v - lo) / bin)];
  std::vector<double> filled;
  for (const auto c : count)
    if (c > 0) filled.push_back(static_cast<double>(c));
  const double threshold = 0.5 * median(filled);
  constexpr std::size_t kMaxGap = 5;
  std::size_t best_points = 0, best_first = 0, best_last = 0;
  for (std::size_t b = 0; b < bins;) {
    if (static_cast<double>(count[b]) < threshold) {
      ++b;
      continue;
    }
    std::size_t first = b, last = b, points = 0, gap = 0;
    for (; b < bins && gap <= kMaxGap; ++b) {
      points += count[b];
      if (static_cast<double>(count[b]) >= threshold) {
        last = b;
        gap = 0;
      } else {
        ++gap;
      }
    }
    if (points > best_points) {
      best_points = points;
      best_first = first;
      best_last = last;
    }
  }
  return std::pair{lo + static_cast<double>(best_first) * bin,
                   lo + static_cast<double>(best_last + 1) * bin};
}

// True when the point is not beyond any outer wall by more than the margin.
bool inFootprint(const std::vector<DetectedPlane>& walls, const Eigen::Vector3d& p,
                 double margin_mm) {
  for (const auto& w : walls)
    if (w.plane.signedDistance(p) > margin_mm) return false;
  return true;
}

// inFootprint in the cloud's float frame, for the passes over the whole cloud: the exact test
// runs only for points within kSlackMm of the footprint's edge, far beyond the float test's
// rounding (under 0.05 mm at 100 m), so the verdict is the same at a float test's cost.
class Footprint {
 public:
  Footprint(const std::vector<DetectedPlane>& walls, const Cloud& cloud, double margin_mm)
      : walls_(walls), cloud_(cloud), margin_mm_(margin_mm) {
    for (const auto& w : walls)
      local_.emplace_back(
          w.plane.normal.cast<float>(),
          static_cast<float>(-w.plane.normal.dot(w.plane.point_mm - cloud.origin_mm) - margin_mm));
  }
  [[nodiscard]] bool contains(std::size_t u) const {
    constexpr float kSlackMm = 0.5f;
    const auto& p = cloud_.points[u];
    bool near_edge = false;
    for (const auto& [n, d] : local_) {
      const float beyond = n.dot(p) + d;
      if (beyond > kSlackMm) return false;
      near_edge = near_edge || beyond > -kSlackMm;
    }
    return !near_edge || inFootprint(walls_, cloud_.world(u), margin_mm_);
  }

 private:
  const std::vector<DetectedPlane>& walls_;
  const Cloud& cloud_;
  double margin_mm_;
  std::vector<std::pair<Eigen::Vector3f, float>> local_;
};

// Neighbour distances for the radius filter and the density weights: dm to the
// min_neighbours-th and dk to the 8th neighbour. The radius adapts to the points'
// spacing (3 × the median dm) so that sparse scans keep their faces.
struct Spacing {
  std::vector<double> dm, dk;
  double radius_mm = 0.0;
};

Spacing spacingOf(const std::vector<LocalPoint>& pts, const EndFaceParams& params) {
  const KdTree tree{std::span<const LocalPoint>(pts)};
  const std::size_t m = std::max<std::size_t>(1, params.min_neighbours);
  const std::size_t kd = std::max<std::size_t>(m, 8);
  Spacing out;
  out.dm.resize(pts.size());
  out.dk.resize(pts.size());
  const auto n = static_cast<std::ptrdiff_t>(pts.size());
#pragma omp parallel num_threads(threadsFor(pts.size(), kParallelMinQueries, params.threads))
  {
    std::vector<std::uint32_t> idx(kd + 1);
    std::vector<float> sq(kd + 1);
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      const auto s = static_cast<std::size_t>(i);
      const std::size_t found = tree.knn(pts[s], kd + 1, idx.data(), sq.data());
      // Entry 0 is the point itself.
      out.dm[s] = found > m ? std::sqrt(static_cast<double>(sq[m])) : 1e30;
      out.dk[s] = found > kd ? std::sqrt(static_cast<double>(sq[kd])) : 1e30;
    }
  }
  out.radius_mm = std::max(params.radius_mm, 3.0 * median(out.dm));
  return out;
}

Eigen::Vector3d smallestEigenvector(const Eigen::Matrix3d& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  return eig.eigenvectors().col(0).normalized();
}

// The radius filter's radius for the face points (Spacing): from the spacing of an even
// sample of at most kSpacingSample of them, scaled by √(sample share) back to the whole face.
constexpr std::size_t kSpacingSample = 20000;

double isolationRadius(const Cloud& cloud, const std::vector<std::uint32_t>& on_face,
                       const EndFaceParams& params) {
  const std::vector<std::uint32_t> some = thinEvenly(on_face, kSpacingSample);
  std::vector<LocalPoint> pts(some.size());
  for (std::size_t k = 0; k < some.size(); ++k) pts[k] = cloud.points[some[k]];
  const Spacing sp = spacingOf(pts, params);
  const double share = static_cast<double>(some.size()) / static_cast<double>(on_face.size());
  return std::max(params.radius_mm, 3.0 * median(sp.dm) * std::sqrt(share));
}

// Weighted total least squares (eq. 9 with the density weights ω).
Plane weightedPlane(const Cloud& cloud, const std::vector<std::uint32_t>& idx,
                    const std::vector<double>& weight, const std::vector<std::size_t>& use) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double wsum = 0.0;
  for (const auto k : use) {
    sum += weight[k] * cloud.points[idx[k]].cast<double>();
    wsum += weight[k];
  }
  const Eigen::Vector3d c = sum / wsum;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto k : use) {
    const Eigen::Vector3d d = cloud.points[idx[k]].cast<double>() - c;
    scatter.noalias() += weight[k] * d * d.transpose();
  }
  Plane plane;
  plane.normal = smallestEigenvector(scatter);
  plane.point_mm = cloud.origin_mm + c;
  plane.inliers = use.size();
  return plane;
}

// Radius filter, density weights, a RANSAC plane constrained to be near-perpendicular to
// the axis, then the weighted fit refined by rejecting points beyond k × rms; the plane's
// normal is that of the face's surface, plane and warp (fitFaceSurface), at its centre.
std::optional<Plane> fitFacePlane(const Cloud& cloud, const std::vector<std::uint32_t>& candidates,
                                  const Eigen::Vector3d& axis, const EndFaceParams& params,
                                  std::uint64_t seed) {
  if (candidates.size() < params.min_face_points) return std::nullopt;
  std::vector<LocalPoint> pts(candidates.size());
  for (std::size_t k = 0; k < pts.size(); ++k) pts[k] = cloud.points[candidates[k]];
  const Spacing sp = spacingOf(pts, params);
  std::vector<std::size_t> kept;
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (sp.dm[k] <= sp.radius_mm) kept.push_back(k);
  if (kept.size() < params.min_face_points) return std::nullopt;
  const auto& dk = sp.dk;
  std::vector<double> kept_dk;
  for (const auto k : kept) kept_dk.push_back(dk[k]);
  const double dense = median(kept_dk);
  std::vector<double> weight(pts.size(), 0.0);
  for (const auto k : kept) weight[k] = dk[k] <= dense ? 1.5 : 0.5;

  // Constrained RANSAC on a subset of the kept candidates.
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, kept.size() - 1);
  std::vector<Eigen::Vector3f> subset;
  for (std::size_t k = 0; k < std::min<std::size_t>(4096, kept.size()); ++k)
    subset.push_back(pts[kept[pick(rng)]]);
  std::uniform_int_distribution<std::size_t> pick_subset(0, subset.size() - 1);
  const Eigen::Vector3f a = axis.cast<float>();
  const auto cos_tilt = static_cast<float>(std::cos(params.max_face_tilt_deg * kDeg));
  const auto th = static_cast<float>(params.fit_threshold_mm);
  std::size_t best_count = 0, budget = 2000;
  Eigen::Vector3f best_n = a;
  float best_d = 0.0f;
  for (std::size_t it = 0; it < budget; ++it) {
    const auto& p0 = subset[pick_subset(rng)];
    const Eigen::Vector3f e1 = subset[pick_subset(rng)] - p0;
    const Eigen::Vector3f e2 = subset[pick_subset(rng)] - p0;
    Eigen::Vector3f nrm = e1.cross(e2);
    const float len = nrm.norm();
    if (!(len > 1e-6f * e1.norm() * e2.norm())) continue;
    nrm /= len;
    if (std::abs(nrm.dot(a)) < cos_tilt) continue;
    const float d = -nrm.dot(p0);
    std::size_t count = 0;
    for (const auto& q : subset) count += std::abs(nrm.dot(q) + d) < th;
    if (count > best_count) {
      best_count = count;
      best_n = nrm;
      best_d = d;
      const double omega =
          std::max(0.02, static_cast<double>(count) / static_cast<double>(subset.size()));
      budget = std::min<std::size_t>(2000, ransacIterations(0.99, omega));
    }
  }
  if (best_count < 3) return std::nullopt;

  std::vector<std::size_t> use;
  for (const auto k : kept)
    if (std::abs(best_n.dot(pts[k]) + best_d) < th) use.push_back(k);
  if (use.size() < 3) return std::nullopt;
  Plane plane = weightedPlane(cloud, candidates, weight, use);
  const Eigen::Vector3d centre = extentCentre(pts, use, plane.normal);
  FaceSurface surface = fitFaceSurface(pts, weight, use, plane.normal, centre);
  for (int round = 0; round < 10; ++round) {
    double ss = 0.0;
    for (const auto k : use) {
      const double r = plane.signedDistance(cloud.world(candidates[k]));
      ss += r * r;
    }
    const double rms = std::sqrt(ss / static_cast<double>(use.size()));
    const double cut = std::clamp(params.reject_k * rms, 0.25, params.fit_threshold_mm);
    std::vector<std::size_t> next;
    for (const auto k : kept)
      if (std::abs(plane.signedDistance(cloud.world(candidates[k]))) <= cut) next.push_back(k);
    if (next.size() < 3) break;
    const bool stable = next == use;
    use = std::move(next);
    plane = weightedPlane(cloud, candidates, weight, use);
    surface = fitFaceSurface(pts, weight, use, surface.tangentNormal(), centre);
    plane.normal = surface.tangentNormal();
    plane.rms_mm = rms;
    if (stable) break;
  }
  plane.normal = surface.tangentNormal();
  if (plane.normal.dot(axis) < 0.0) plane.normal = -plane.normal;
  return plane;
}

// x along the section's longer side, signed by world X (world Y when x ⟂ X).
Eigen::Vector3d signedX(Eigen::Vector3d x, const Eigen::Vector3d& z) {
  x = (x - x.dot(z) * z).normalized();
  const bool by_y = std::abs(x.x()) < 1e-3;
  if ((by_y ? x.y() : x.x()) < 0.0) x = -x;
  return x;
}

// 1. Planes on an even subsample, for the axis and the side walls.
PlaneSegmentationResult samplePlanes(const Cloud& sample, const EndFaceParams& params) {
  PlaneSegmentationParams pp = params.planes;
  pp.min_points = std::max(
      pp.min_points,
      static_cast<std::size_t>(params.wall_min_share * static_cast<double>(sample.size())));
  // Fragments far below a wall's size would only cost time here.
  pp.min_candidate_points = std::max(pp.min_candidate_points, pp.min_points / 4);
  pp.seed = params.seed;
  pp.threads = params.threads;
  return segmentPlanes(sample, pp);
}

// 2. The axis; returns the planes that agree with it.
std::vector<std::size_t> axisOf(const PlaneSegmentationResult& seg, const Cloud& sample,
                                const EndFaceParams& params, EndFacesResult& result) {
  std::vector<std::size_t> vertical;
  if (auto est = findSegmentAxis(seg.planes, sample, params.axis)) {
    result.axis = est->axis;
    result.lying = est->lying;
    vertical = std::move(est->supporters);
    result.warnings.insert(result.warnings.end(), est->warnings.begin(), est->warnings.end());
  } else {
    result.warnings.push_back(
        "no two side walls fix the segment axis; world Z taken, faces may be off");
    vertical = axisSupporters(seg.planes, result.axis, std::sin(params.axis.wall_tilt_deg * kDeg));
  }
  return vertical;
}

// 3. The outer walls' points from the whole cloud (those left with fewer than three dropped).
void wallPoints(const Cloud& cloud, std::vector<DetectedPlane>& walls, const EndFaceParams& params,
                PointMask& mask, EndFacesResult& result) {
  std::vector<std::pair<Eigen::Vector3f, float>> wall_local;
  for (const auto& w : walls)
    wall_local.emplace_back(
        w.plane.normal.cast<float>(),
        static_cast<float>(-w.plane.normal.dot(w.plane.point_mm - cloud.origin_mm)));
  const auto wall_th = static_cast<float>(params.planes.distance_threshold_mm);
  mask.mark(cloud.size(), params.threads, [&](std::size_t i) {
    const auto& p = cloud.points[i];
    unsigned bits = 0;
    for (std::size_t w = 0; w < wall_local.size(); ++w)
      if (std::abs(wall_local[w].first.dot(p) + wall_local[w].second) < wall_th) bits |= 1u << w;
    return bits;
  });
  std::vector<std::vector<std::uint32_t>> inliers(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) inliers[w] = mask.select(static_cast<unsigned>(w));
  for (std::size_t w = 0; w < walls.size(); ++w)
    if (inliers[w].size() >= 3) walls[w].inliers = std::move(inliers[w]);
  std::erase_if(walls, [](const DetectedPlane& w) { return w.inliers.size() < 3; });
  if (walls.empty())
    result.warnings.push_back("no outer side wall found");
  else if (walls.size() < 4)
    result.warnings.push_back("only " + std::to_string(walls.size()) +
                              " of 4 outer side walls found");
}

// 4. The segment's extent along the axis: from the walls, else robust height quantiles.
std::pair<double, double> segmentExtent(const std::vector<float>& wall_h, const Cloud& cloud,
                                        const Eigen::Vector3f& axis_f, std::size_t sample_size,
                                        EndFacesResult& result) {
  if (const auto ext = wallExtent(wall_h)) return *ext;
  std::vector<float> hs;
  for (std::size_t i = 0; i < sample_size; ++i)
    hs.push_back(axis_f.dot(cloud.points[i * cloud.size() / sample_size]));
  result.warnings.push_back("segment extent from height quantiles, not from side walls");
  return {quantile(hs, 0.001), quantile(hs, 0.999)};
}

// 5. The faces sought (s = 0 upper, 1 lower): candidates in the band at each one's `ref`, a
// plane fit, the face slab and the probe slab, then the face points. Each of the two passes
// over the cloud serves both faces, and a face's candidates are listed only as thinned for
// the fit. A face not found is std::nullopt with a warning, the upper face's first.
std::array<std::optional<EndFace>, 2> findFaces(const Cloud& cloud,
                                                const std::vector<DetectedPlane>& walls,
                                                const Eigen::Vector3d& axis, int sought,
                                                const std::array<double, 2>& ref,
                                                const EndFaceParams& params, PointMask& mask,
                                                EndFacesResult& result) {
  const Eigen::Vector3f axis_f = axis.cast<float>();
  const Footprint footprint(walls, cloud, params.footprint_margin_mm);
  mask.mark(cloud.size(), params.threads, [&](std::size_t u) {
    const auto h = static_cast<double>(axis_f.dot(cloud.points[u]));
    unsigned m = 0;
    for (int s = 0; s < sought; ++s)
      if (std::abs(h - ref[static_cast<std::size_t>(s)]) <= params.band_mm) m |= 1u << s;
    if (m != 0 && !footprint.contains(u)) m = 0;
    return m;
  });
  std::array<std::string, 2> warning;
  std::array<std::optional<Plane>, 2> fit;
  std::array<double, 2> tol{};
  for (int s = 0; s < sought; ++s) {
    const auto k = static_cast<std::size_t>(s);
    const char* name = s == 0 ? "upper" : "lower";
    const std::vector<std::uint32_t> fit_points =
        mask.select(static_cast<unsigned>(s), params.max_fit_points);
    result.points_used += fit_points.size();
    fit[k] = fitFacePlane(cloud, fit_points, axis, params,
                          params.seed + static_cast<std::uint64_t>(s) + 1);
    if (!fit[k]) {
      warning[k] = std::string("no ") + name +
                   " end face: no plane across the axis near the segment's " +
                   (s == 0 ? "top" : "bottom");
    } else if (fit[k]->normal.cross(axis).norm() > std::sin(params.max_face_tilt_deg * kDeg)) {
      warning[k] = std::string("no ") + name + " end face: the best plane is tilted to the axis";
      fit[k].reset();
    } else {
      tol[k] = params.face_tolerance_mm > 0.0 ? params.face_tolerance_mm
                                              : std::max(1.5, 3.0 * fit[k]->rms_mm);
    }
  }

  // Bit 2s: face s's slab; bit 2s + 1: its probe slab face_probe_mm inside.
  std::array<Eigen::Vector3f, 2> fn;
  std::array<float, 2> fd{}, probe{};
  for (std::size_t k = 0; k < 2; ++k) {
    if (!fit[k]) continue;
    fn[k] = fit[k]->normal.cast<float>();
    fd[k] = static_cast<float>(-fit[k]->normal.dot(fit[k]->point_mm - cloud.origin_mm));
    probe[k] = static_cast<float>((k == 0 ? 1.0 : -1.0) * params.face_probe_mm);
  }
  if (fit[0] || fit[1]) {
    mask.mark(cloud.size(), params.threads, [&](std::size_t u) {
      unsigned m = 0;
      for (std::size_t k = 0; k < 2; ++k) {
        if (!fit[k]) continue;
        const float d = fn[k].dot(cloud.points[u]) + fd[k];
        if (std::abs(d) <= tol[k])
          m |= 1u << (2 * k);
        else if (std::abs(d + probe[k]) <= tol[k])
          m |= 2u << (2 * k);
      }
      if (m != 0 && !footprint.contains(u)) m = 0;
      return m;
    });
  }

  std::array<std::optional<EndFace>, 2> faces;
  for (int s = 0; s < sought; ++s) {
    const auto k = static_cast<std::size_t>(s);
    if (!fit[k]) continue;
    const char* name = s == 0 ? "upper" : "lower";
    const std::size_t in_face = mask.count(static_cast<unsigned>(2 * k)),
                      in_probe = mask.count(static_cast<unsigned>(2 * k + 1));
    const double contrast =
        static_cast<double>(in_face) / static_cast<double>(std::max<std::size_t>(1, in_probe));
    if (in_face < params.min_face_points || contrast < params.min_face_contrast) {
      warning[k] = std::string("no ") + name + " end face: the plane near the " +
                   (s == 0 ? "top" : "bottom") + " holds " + std::to_string(in_face) + " points, " +
                   twoDecimals(contrast) + "× those just inside";
      continue;
    }
    std::vector<std::uint32_t> on_face = mask.select(static_cast<unsigned>(2 * k));
    // Isolated points in the slab (outliers crossing it) are no part of the face.
    const double radius = isolationRadius(cloud, on_face, params);
    const Eigen::Vector3d sum =
        dropIsolated(cloud, on_face, fit[k]->normal, radius, params.min_neighbours);

    EndFace face;
    face.side = s == 0 ? FaceSide::Upper : FaceSide::Lower;
    if (contrast < 2.0 * params.min_face_contrast)
      face.warnings.push_back("weak face: its slab holds only " + std::to_string(contrast) +
                              "× the points of a slab just inside");
    // A few outliers crossing the slab are routine; many mean a noisy scan.
    if (50 * (in_face - on_face.size()) > in_face)
      face.warnings.push_back(std::to_string(in_face - on_face.size()) +
                              " isolated points near the face plane dropped");
    face.plane = *fit[k];
    // The frame's origin: the face points' centroid on the face plane.
    const Eigen::Vector3d c = cloud.origin_mm + sum / static_cast<double>(on_face.size());
    face.frame.origin_mm = c - face.plane.signedDistance(c) * face.plane.normal;
    face.contrast = contrast;
    face.indices = std::move(on_face);
    faces[k] = std::move(face);
  }
  for (const auto& w : warning)
    if (!w.empty()) result.warnings.push_back(w);
  return faces;
}

// 6. The plan frames' x: along the longer side, from the walls' directions when known; sets
// the section's length and width.
Eigen::Vector3d planX(const Cloud& cloud, const std::vector<DetectedPlane>& walls,
                      const EndFace& first, const Eigen::Vector3d& axis, EndFacesResult& result) {
  Eigen::Vector3d u_dir;
  if (!walls.empty()) {
    u_dir = walls.front().plane.normal;
  } else {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto i : first.indices) c += cloud.points[i].cast<double>();
    c /= static_cast<double>(first.indices.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const auto i : first.indices) {
      Eigen::Vector3d d = cloud.points[i].cast<double>() - c;
      d -= d.dot(axis) * axis;
      scatter += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    u_dir = eig.eigenvectors().col(2);
  }
  u_dir = (u_dir - u_dir.dot(axis) * axis).normalized();
  const Eigen::Vector3d v_dir = axis.cross(u_dir).normalized();
  // Sizes along u and v: between opposite outer walls, else the face points' spread.
  const auto spread = [&](const Eigen::Vector3d& dir) {
    double between = 0.0;
    for (const auto& a : walls)
      for (const auto& b : walls)
        if (a.plane.normal.dot(dir) > 0.9 && b.plane.normal.dot(dir) < -0.9)
          between = dir.dot(a.plane.point_mm - b.plane.point_mm);
    if (between > 0.0) return between;
    std::vector<float> t;
    for (const auto i : first.indices)
      t.push_back(static_cast<float>(dir.cast<float>().dot(cloud.points[i])));
    return quantile(t, 0.995) - quantile(t, 0.005);
  };
  const double su = spread(u_dir), sv = spread(v_dir);
  // x runs along the long walls (those whose normals are across the long side), so that
  // an out-of-square section takes its x from the long sides, not the short ones.
  const Eigen::Vector3d along = su >= sv ? u_dir : v_dir;
  Eigen::Vector3d x_sum = Eigen::Vector3d::Zero();
  for (const auto& w : walls) {
    const Eigen::Vector3d t = axis.cross(w.plane.normal);
    if (std::abs(t.normalized().dot(along)) > 0.9)
      x_sum += t.dot(along) > 0.0 ? t : Eigen::Vector3d(-t);
  }
  result.length_mm = std::max(su, sv);
  result.width_mm = std::min(su, sv);
  return signedX(x_sum.norm() > 0.0 ? x_sum : along, axis);
}

// The face's plan frame (its origin set with the points), plan points and rms about its plane.
void finishFace(const Cloud& cloud, const Eigen::Vector3d& axis, const Eigen::Vector3d& x_axis,
                EndFace& face) {
  face.frame.z_axis = axis;
  face.frame.x_axis = x_axis;
  face.frame.y_axis = axis.cross(x_axis).normalized();
  reserveHuge(face.plan_points_mm, face.indices.size());
  double ss = 0.0;
  for (const auto i : face.indices) {
    const Eigen::Vector3d p = cloud.world(i);
    face.plan_points_mm.push_back(face.frame.toPlan(p));
    const double d = face.plane.signedDistance(p);
    ss += d * d;
  }
  face.rms_mm = std::sqrt(ss / static_cast<double>(face.indices.size()));
  face.plane.rms_mm = face.rms_mm;
  face.plane.inliers = face.indices.size();
}

}  // namespace

EndFacesResult extractEndFaces(const Cloud& cloud, const EndFaceParams& params) {
  const Stopwatch clock;
  if (params.threads < 1 || !(params.band_mm > 0.0) || !(params.fit_threshold_mm > 0.0) ||
      !(params.reject_k > 0.0) || params.plane_sample_points < 3 || params.max_fit_points < 3)
    throw Error(kStage, "invalid end-face parameters");
  if (cloud.size() < std::max<std::size_t>(params.min_face_points, 100))
    throw Error(kStage, "the scan is empty or too small for end faces (" +
                            std::to_string(cloud.size()) + " points)");
  EndFacesResult result;
  const Cloud sample = selectPoints(cloud, evenSample(cloud.size(), params.plane_sample_points));
  const PlaneSegmentationResult seg = samplePlanes(sample, params);
  const std::vector<std::size_t> vertical = axisOf(seg, sample, params, result);
  result.points_used = sample.size();
  result.axis_planes = vertical.size();
  std::vector<DetectedPlane> walls = outerWalls(seg.planes, vertical, result.axis, sample, params);
  PointMask mask;
  wallPoints(cloud, walls, params, mask, result);
  std::vector<float> wall_h = wallHeights(cloud, walls, result.axis.cast<float>());
  // 3b. The outer walls refitted within the section, then the axis from them. Twice, with the
  // heights redone along the new axis: the first ends are along the sample axis, which a clutter
  // plane can tilt by milliradians (tens of mm over a wall, the face band's width).
  const std::vector<Plane> found = planesOf(walls);
  for (int round = 0; round < 2; ++round) {
    refitWalls(cloud, walls, found, result.axis.cast<float>(), wallExtent(wall_h), params);
    result.axis = axisOfWalls(walls, result.axis);
    wall_h = wallHeights(cloud, walls, result.axis.cast<float>());
  }
  const Eigen::Vector3d axis = result.axis;
  const Eigen::Vector3f axis_f = axis.cast<float>();
  const auto [h_bottom, h_top] = segmentExtent(wall_h, cloud, axis_f, sample.size(), result);

  // Bands that overlap would find one plane twice: then only the upper face is sought.
  const bool flat = h_top - h_bottom < 2.0 * params.band_mm;
  if (flat)
    result.warnings.push_back("the scan is flat along the axis; only an upper face is sought");
  std::array<std::optional<EndFace>, 2> faces =
      findFaces(cloud, walls, axis, flat ? 1 : 2, {h_top, h_bottom}, params, mask, result);
  if (!faces[0] && !faces[1])
    throw Error(kStage,
                "no detectable end face: " + (result.warnings.empty()
                                                  ? std::string("no plane across the axis")
                                                  : result.warnings.back()),
                ErrorKind::NotFound);

  const Eigen::Vector3d x_axis =
      planX(cloud, walls, faces[0] ? *faces[0] : *faces[1], axis, result);
  for (auto& slot : faces)
    if (slot) finishFace(cloud, axis, x_axis, *slot);
  result.upper = std::move(faces[0]);
  result.lower = std::move(faces[1]);
  result.side_walls = std::move(walls);
  result.elapsed_ms = clock.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
