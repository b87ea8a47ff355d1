// The segment axis. A segment is an open box: four side walls along its axis, end faces
// across it that are rings (plate sections), not plates. Along a wrong axis of the same
// box, two of the side walls stand across the axis as whole plates and close it. So every
// cross product of two planes' normals is a candidate, weighted by the planes it is
// perpendicular to, and a candidate counts only if no filled plane across it lies within
// the filled walls' extent. The ground is a filled plane too, but it reaches well beyond
// the walls' footprint (and lies below them for a standing segment), so it closes nothing.
// Standing segments are searched first within max_axis_tilt_deg of +Z, exactly as before
// lying segments were handled; only when that axis is closed is every direction searched.
#include "engine/planes/SegmentAxis.h"

#include "engine/core/Error.h"
#include "engine/core/Statistics.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace towerscan::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// Points per plane read for its shape: plenty for quantiles and a 60 × 60 occupancy grid.
constexpr std::size_t kShapePoints = 20000;

Eigen::Vector3d smallestEigenvector(const Eigen::Matrix3d& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  return eig.eigenvectors().col(0).normalized();
}

std::vector<Eigen::Vector3d> shapePoints(const DetectedPlane& plane, const Cloud& sample) {
  const std::size_t n = plane.inliers.size();
  const std::size_t m = std::min(n, kShapePoints);
  std::vector<Eigen::Vector3d> out(m);
  for (std::size_t k = 0; k < m; ++k)
    out[k] = sample.points[plane.inliers[k * n / m]].cast<double>();
  return out;
}

// Share of the plane's extent its points occupy: along its own principal directions, over
// the 2–98 % quantile box, in cells that a filled plate of this many points fills (about
// four points a cell) and no coarser than a sixtieth of the box.
double fillOf(const DetectedPlane& plane, const Cloud& sample) {
  const std::vector<Eigen::Vector3d> pts = shapePoints(plane, sample);
  if (pts.size() < 10) return 0.0;
  const Eigen::Vector3d& n = plane.plane.normal;
  Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> uv(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) {
    uv[k] = {e1.dot(pts[k]), e2.dot(pts[k])};
    mean += uv[k];
  }
  mean /= static_cast<double>(uv.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& q : uv) cov += (q - mean) * (q - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d a = eig.eigenvectors().col(1), b = eig.eigenvectors().col(0);
  std::vector<double> s(uv.size()), t(uv.size());
  for (std::size_t k = 0; k < uv.size(); ++k) {
    s[k] = a.dot(uv[k] - mean);
    t[k] = b.dot(uv[k] - mean);
  }
  const double s0 = quantile(s, 0.02), s1 = quantile(s, 0.98);
  const double t0 = quantile(t, 0.02), t1 = quantile(t, 0.98);
  const double ds = s1 - s0, dt = t1 - t0;
  if (!(ds > 0.0) || !(dt > 0.0)) return 0.0;
  const double cell =
      std::max(std::max(ds, dt) / 60.0, 2.0 * std::sqrt(ds * dt / static_cast<double>(uv.size())));
  const auto cols = static_cast<std::size_t>(std::ceil(ds / cell));
  const auto rows = static_cast<std::size_t>(std::ceil(dt / cell));
  std::vector<std::uint8_t> seen(cols * rows, 0);
  for (std::size_t k = 0; k < uv.size(); ++k) {
    if (s[k] < s0 || s[k] >= s1 || t[k] < t0 || t[k] >= t1) continue;
    const auto c = std::min(cols - 1, static_cast<std::size_t>((s[k] - s0) / cell));
    const auto r = std::min(rows - 1, static_cast<std::size_t>((t[k] - t0) / cell));
    seen[r * cols + c] = 1;
  }
  return static_cast<double>(std::count(seen.begin(), seen.end(), 1)) /
         static_cast<double>(seen.size());
}

struct Extent {
  double lo = 1e300, hi = -1e300;
  void add(double a, double b) {
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
  [[nodiscard]] double size() const { return hi - lo; }
  [[nodiscard]] bool contains(double a, double b, double margin) const {
    return a >= lo - margin && b <= hi + margin;
  }
};

std::pair<double, double> spread(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& d,
                                 double q) {
  std::vector<double> v(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) v[k] = d.dot(pts[k]);
  return {quantile(v, q), quantile(std::move(v), 1.0 - q)};
}

class AxisSearch {
 public:
  AxisSearch(const std::vector<DetectedPlane>& planes, const Cloud& sample,
             const SegmentAxisParams& params)
      : planes_(planes), params_(params), sin_tilt_(std::sin(params.wall_tilt_deg * kDeg)) {
    for (const auto& pl : planes) {
      shapes_.push_back(shapePoints(pl, sample));
      fill_.push_back(fillOf(pl, sample));
    }
  }

  // Why `a` is no segment axis, or empty when it may be one.
  [[nodiscard]] std::string closedBecause(const Eigen::Vector3d& a) const {
    // Side walls seen at grazing angles from low stations fill less than a plate across
    // the axis seen whole: half the fill makes a wall.
    std::vector<std::size_t> walls;
    for (const auto k : axisSupporters(planes_, a, sin_tilt_))
      if (fill_[k] >= 0.5 * params_.min_fill) walls.push_back(k);
    bool crossed = false;
    for (const auto i : walls)
      for (const auto j : walls)
        crossed = crossed || planes_[i].plane.normal.cross(planes_[j].plane.normal).norm() >
                                 std::sin(45.0 * kDeg);
    if (!crossed) return "no two side walls at right angles along it fill their extent";
    std::size_t heaviest = walls.front();
    for (const auto k : walls)
      if (planes_[k].inliers.size() > planes_[heaviest].inliers.size()) heaviest = k;
    Eigen::Vector3d u = planes_[heaviest].plane.normal;
    u = (u - u.dot(a) * a).normalized();
    const Eigen::Vector3d w = a.cross(u);
    Extent along, across_u, across_w;
    for (const auto k : walls) {
      const auto [a0, a1] = spread(shapes_[k], a, 0.005);
      along.add(a0, a1);
      const auto [u0, u1] = spread(shapes_[k], u, 0.02);
      across_u.add(u0, u1);
      const auto [w0, w1] = spread(shapes_[k], w, 0.02);
      across_w.add(w0, w1);
    }
    const double along_margin = 0.03 * along.size() + 50.0;
    const double lateral_margin = 0.1 * std::max(across_u.size(), across_w.size()) + 200.0;
    const double cos_tilt = std::cos(params_.wall_tilt_deg * kDeg);
    for (std::size_t k = 0; k < planes_.size(); ++k) {
      if (fill_[k] < params_.min_fill || std::abs(planes_[k].plane.normal.dot(a)) < cos_tilt)
        continue;
      const auto [a0, a1] = spread(shapes_[k], a, 0.02);
      const auto [u0, u1] = spread(shapes_[k], u, 0.02);
      const auto [w0, w1] = spread(shapes_[k], w, 0.02);
      if (along.contains(0.5 * (a0 + a1), 0.5 * (a0 + a1), along_margin) &&
          across_u.contains(u0, u1, lateral_margin) && across_w.contains(w0, w1, lateral_margin))
        return "a whole plate (" + std::to_string(planes_[k].inliers.size()) +
               " sample points) closes the box across it";
    }
    return {};
  }

  // The heaviest candidate within `max_tilt_deg` of +Z (or of any direction when 90), refined
  // as the smallest-eigenvalue direction of its supporters' weighted normal scatter.
  // With `open_only`, closed candidates are skipped (their reasons go to `closed`).
  [[nodiscard]] std::optional<SegmentAxis> best(double max_tilt_deg, bool open_only,
                                                std::vector<std::string>& closed) const {
    const double cos_axis = std::cos(max_tilt_deg * kDeg);
    std::optional<SegmentAxis> out;
    double best_weight = 0.0;
    for (std::size_t i = 0; i < planes_.size(); ++i) {
      for (std::size_t j = i + 1; j < planes_.size(); ++j) {
        const Eigen::Vector3d c = planes_[i].plane.normal.cross(planes_[j].plane.normal);
        if (c.norm() < std::sin(45.0 * kDeg)) continue;  // near-parallel pairs fix no axis
        const Eigen::Vector3d a = upward(c.normalized());
        if (max_tilt_deg < 90.0 && a.z() < cos_axis) continue;
        auto sup = axisSupporters(planes_, a, sin_tilt_);
        const double w = weightOf(sup);
        if (!(w > best_weight)) continue;
        if (open_only) {
          if (const std::string why = closedBecause(a); !why.empty()) {
            closed.push_back(why);
            continue;
          }
        }
        best_weight = w;
        out = SegmentAxis{a, std::move(sup), false, {}};
      }
    }
    if (!out) return out;
    for (int round = 0; round < 3; ++round) {
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      for (const auto k : out->supporters) {
        const Eigen::Vector3d& n = planes_[k].plane.normal;
        scatter += static_cast<double>(planes_[k].inliers.size()) * n * n.transpose();
      }
      out->axis = upward(smallestEigenvector(scatter));
      out->supporters = axisSupporters(planes_, out->axis, sin_tilt_);
    }
    return out;
  }

  // Up for a standing axis; for a lying one (more than 45° from Z) the hint decides, else
  // the sense whose largest world component is positive (the shape cannot tell the ends apart).
  [[nodiscard]] Eigen::Vector3d upward(Eigen::Vector3d a) const {
    if (std::abs(a.z()) >= std::cos(45.0 * kDeg)) return a.z() < 0.0 ? Eigen::Vector3d(-a) : a;
    if (params_.up_hint.squaredNorm() > 0.0)
      return a.dot(params_.up_hint) < 0.0 ? Eigen::Vector3d(-a) : a;
    Eigen::Index big = 0;
    a.cwiseAbs().maxCoeff(&big);
    return a[big] < 0.0 ? Eigen::Vector3d(-a) : a;
  }

 private:
  [[nodiscard]] double weightOf(const std::vector<std::size_t>& ks) const {
    double w = 0.0;
    for (const auto k : ks) w += static_cast<double>(planes_[k].inliers.size());
    return w;
  }

  const std::vector<DetectedPlane>& planes_;
  const SegmentAxisParams& params_;
  double sin_tilt_;
  std::vector<std::vector<Eigen::Vector3d>> shapes_;
  std::vector<double> fill_;
};

}  // namespace

std::vector<std::size_t> axisSupporters(const std::vector<DetectedPlane>& planes,
                                        const Eigen::Vector3d& axis, double sin_tilt) {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < planes.size(); ++k)
    if (std::abs(planes[k].plane.normal.dot(axis)) < sin_tilt) out.push_back(k);
  return out;
}

std::optional<SegmentAxis> findSegmentAxis(const std::vector<DetectedPlane>& planes,
                                           const Cloud& sample, const SegmentAxisParams& params) {
  const AxisSearch search(planes, sample, params);
  std::vector<std::string> closed;
  auto standing = search.best(params.max_axis_tilt_deg, false, closed);
  if (standing && search.closedBecause(standing->axis).empty()) return standing;
  auto any = search.best(90.0, true, closed);
  if (!any) {
    if (!standing && closed.empty()) return std::nullopt;  // no two planes fix any axis
    throw Error("faces",
                "no segment axis: the scan is no open box along any direction its planes fix (" +
                    (closed.empty() ? std::string("no candidate") : closed.front()) +
                    "); a segment needs two pairs of side walls seen as whole plates",
                ErrorKind::NotFound);
  }
  any->lying = std::abs(any->axis.z()) < std::cos(45.0 * kDeg);
  if (any->lying)
    any->warnings.push_back(
        std::string("the segment lies on its side (axis ") +
        std::to_string(static_cast<int>(
            std::lround(std::acos(std::min(1.0, std::abs(any->axis.z()))) / kDeg))) +
        "° from vertical): which end face is upper cannot be told from its shape; " +
        (params.up_hint.squaredNorm() > 0.0
             ? "the up hint decides"
             : "upper is the end towards the axis's largest positive "
               "world component (give an up hint to choose)"));
  return any;
}

}  // namespace towerscan::engine
