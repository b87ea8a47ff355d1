// Line-fit corners: the default corner method of issue 3 §4, replacing the alpha-shape
// paper's extremum corners (Sec. 3.2.1, eqs. 15–18), which sit on whatever boundary
// point is most extreme and so move with chamfers, rounding and sampling.
//
// Each outer side is a line e = c + a·s in a side-local frame (e across, outward; s
// along). Two independent estimates are fused by their covariances:
//  - the outer boundary points of the face (an IRLS regression, Tukey biweight);
//  - the outer side wall within a band near the face: the regression e = c + a·s + b·h
//    (h the height above the face plane) is a robust plane, and h = 0 is its
//    intersection with the face plane. The wall is the plate's outer surface, which the
//    outer ring's boundary meets, so both estimate the same line.
// Points near the corners are left out. A side whose estimates near the face miss or
// cover too little of it (its wall hidden there by supports, its boundary thin from
// chamfers and partial visibility) takes its line from its wall further off alone,
// extrapolated to h = 0, with a larger uncertainty. Adjacent lines intersect at the
// corners; the corner covariance is J·C·Jᵀ over the two lines' (c, a) covariances.
#include "engine/corners/LineFitCorners.h"

#include "engine/core/Error.h"
#include "engine/core/Statistics.h"
#include "engine/core/Stopwatch.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace towerscan::engine {
namespace {

constexpr std::array<const char*, 4> kSideNames = {"bottom", "right", "top", "left"};
constexpr double kTukey = 4.685;
constexpr double kMadToSigma = 1.4826;
constexpr double kMinScaleMm = 0.05;

/// A side's first estimate: from corner k to corner k+1 (counter-clockwise).
struct SideFrame {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  Eigen::Vector2d along = Eigen::Vector2d::UnitX();
  Eigen::Vector2d outward = -Eigen::Vector2d::UnitY();
  double half_length_mm = 0.0;
};

struct Sample {
  double e = 0.0;  // across, outward
  double s = 0.0;  // along
  double h = 0.0;  // height above the face plane
};

/// (c, a) of e = c + a·s with its covariance.
struct LineFit {
  bool ok = false;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();
  std::size_t inliers = 0;
  double rms_mm = 0.0;
  double s_min = 0.0;
  double s_max = 0.0;
};

/// IRLS with Tukey weights of e on (1, s) or (1, s, h).
LineFit robustFit(const std::vector<Sample>& samples, bool with_height, int iterations) {
  LineFit fit;
  const int k = with_height ? 3 : 2;
  if (samples.size() < static_cast<std::size_t>(k) + 2) return fit;
  std::vector<double> es(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) es[i] = samples[i].e;
  Eigen::Vector3d beta(median(es), 0.0, 0.0);
  Eigen::Matrix3d normal = Eigen::Matrix3d::Identity();
  double scale = 0.0;
  std::vector<double> residual(samples.size());
  for (int it = 0; it <= iterations; ++it) {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const auto& p = samples[i];
      residual[i] = p.e - (beta[0] + beta[1] * p.s + beta[2] * p.h);
    }
    std::vector<double> abs_res(residual.size());
    std::transform(residual.begin(), residual.end(), abs_res.begin(),
                   [](double r) { return std::abs(r); });
    scale = std::max(kMadToSigma * median(abs_res), kMinScaleMm);
    if (it == iterations) break;
    normal.setZero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double u = residual[i] / (kTukey * scale);
      if (std::abs(u) >= 1.0) continue;
      const double w = (1.0 - u * u) * (1.0 - u * u);
      const Eigen::Vector3d row(1.0, samples[i].s, with_height ? samples[i].h : 0.0);
      normal += w * row * row.transpose();
      rhs += w * samples[i].e * row;
    }
    if (!with_height) normal(2, 2) = 1.0;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
    if (ldlt.info() != Eigen::Success || std::abs(normal.determinant()) < 1e-12) return fit;
    beta = ldlt.solve(rhs);
  }
  // Covariance from the inliers of the last weights: sigma² (XᵀWX)⁻¹.
  double sum_w = 0.0;
  double sum_wr2 = 0.0;
  double sum_r2 = 0.0;
  fit.s_min = std::numeric_limits<double>::infinity();
  fit.s_max = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double u = residual[i] / (kTukey * scale);
    if (std::abs(u) >= 1.0) continue;
    const double w = (1.0 - u * u) * (1.0 - u * u);
    sum_w += w;
    sum_wr2 += w * residual[i] * residual[i];
    sum_r2 += residual[i] * residual[i];
    ++fit.inliers;
    fit.s_min = std::min(fit.s_min, samples[i].s);
    fit.s_max = std::max(fit.s_max, samples[i].s);
  }
  if (fit.inliers < static_cast<std::size_t>(k) + 2 || sum_w <= static_cast<double>(k)) return fit;
  const double sigma2 = sum_wr2 / (sum_w - static_cast<double>(k));
  const Eigen::Matrix3d cov = sigma2 * normal.inverse();
  fit.ok = true;
  fit.x = beta.head<2>();
  fit.cov = cov.topLeftCorner<2, 2>();
  fit.rms_mm = std::sqrt(sum_r2 / static_cast<double>(fit.inliers));
  return fit;
}

/// The strip's points as a flat density from its inner bound `floor` (the line
/// (b₀ − w) + a₀·s) out to the edge b + a·s, blurred by noise σ, with 1 % spread evenly over the
/// strip: the negative log-likelihood of x = (b − b₀, (a − a₀)·scale, log σ).
struct RingEdgeModel {
  const std::vector<Sample>& strip;
  Eigen::Vector2d floor;  // (b₀ − w, a₀)
  double w = 0.0;
  double scale = 1.0;
  double width = 1.0;  // the strip's full width, for the even share

  [[nodiscard]] double operator()(const Eigen::Vector3d& x) const {
    constexpr double kEven = 0.01;
    const double sigma = std::exp(std::clamp(x[2], -2.3, 2.5));
    const double b = floor[0] + w + x[0];
    const double a = floor[1] + x[1] / scale;
    double nll = 0.0;
    for (const auto& p : strip) {
      const double depth = b + a * p.s - (floor[0] + floor[1] * p.s);
      if (depth <= 1.0) return std::numeric_limits<double>::infinity();
      const double inside = b + a * p.s - p.e;
      const double flat = 0.5 * std::erfc(-inside / (sigma * std::numbers::sqrt2));
      nll -= std::log((1.0 - kEven) * flat / depth + kEven / width);
    }
    return nll;
  }
};

/// Nelder-Mead from x0 with the given steps: the minimum of f.
template <typename F>
Eigen::Vector3d nelderMead(const F& f, const Eigen::Vector3d& x0, const Eigen::Vector3d& step) {
  std::array<Eigen::Vector3d, 4> v;
  std::array<double, 4> fv{};
  for (std::size_t i = 0; i < 4; ++i) {
    v[i] = x0;
    if (i > 0) v[i][static_cast<Eigen::Index>(i - 1)] += step[static_cast<Eigen::Index>(i - 1)];
    fv[i] = f(v[i]);
  }
  for (int it = 0; it < 400; ++it) {
    std::array<std::size_t, 4> o = {0, 1, 2, 3};
    std::sort(o.begin(), o.end(), [&](std::size_t a, std::size_t b) { return fv[a] < fv[b]; });
    if (std::abs(fv[o[3]] - fv[o[0]]) < 1e-9 * (1.0 + std::abs(fv[o[0]]))) break;
    const Eigen::Vector3d centre = (v[o[0]] + v[o[1]] + v[o[2]]) / 3.0;
    const auto at = [&](double t) { return Eigen::Vector3d(centre + t * (v[o[3]] - centre)); };
    const Eigen::Vector3d reflected = at(-1.0);
    const double fr = f(reflected);
    if (fr < fv[o[0]]) {
      const Eigen::Vector3d expanded = at(-2.0);
      const double fe = f(expanded);
      v[o[3]] = fe < fr ? expanded : reflected;
      fv[o[3]] = std::min(fe, fr);
    } else if (fr < fv[o[2]]) {
      v[o[3]] = reflected;
      fv[o[3]] = fr;
    } else {
      const Eigen::Vector3d contracted = at(0.5);
      const double fc = f(contracted);
      if (fc < fv[o[3]]) {
        v[o[3]] = contracted;
        fv[o[3]] = fc;
      } else {
        for (std::size_t i = 1; i < 4; ++i) {
          v[o[i]] = v[o[0]] + 0.5 * (v[o[i]] - v[o[0]]);
          fv[o[i]] = f(v[o[i]]);
        }
      }
    }
  }
  const auto best = static_cast<std::size_t>(std::min_element(fv.begin(), fv.end()) - fv.begin());
  return v[best];
}

/// The edge line's maximum-likelihood refinement of `fit` (a sparse ring's mean is set by how
/// its few points fall across the strip; their outermost ones fix the edge far better), with
/// the covariance from the likelihood's curvature.
void refineRingEdge(const std::vector<Sample>& strip, const LineFitParams& params, double w,
                    LineFit& fit) {
  const double scale = std::max(1.0, 0.5 * (fit.s_max - fit.s_min));
  const RingEdgeModel model{strip, Eigen::Vector2d(fit.x[0] - w, fit.x[1]), w, scale,
                            w + params.side_tolerance_mm};
  const Eigen::Vector3d x =
      nelderMead(model, Eigen::Vector3d::Zero(), Eigen::Vector3d(2.0, 2.0, 0.7));
  // A sharp edge's estimate is off by about the points' spacing across the strip (w / n),
  // a blurred one's by the blur over the points' square root; the slope by that over the
  // strip's length.
  const auto n = static_cast<double>(strip.size());
  const double sigma = std::exp(std::clamp(x[2], -2.3, 2.5));
  const double var_b = (w / n) * (w / n) + sigma * sigma / n;
  const double length = std::max(1.0, fit.s_max - fit.s_min);
  fit.x = Eigen::Vector2d(fit.x[0] + x[0], fit.x[1] + x[1] / scale);
  fit.cov = Eigen::Vector2d(var_b, 12.0 * var_b / (length * length)).asDiagonal();
  fit.rms_mm = sigma;
}

/// A side's boundary line from the face points near it, (e, s) in the side's frame: the outer
/// edge e = b + a·s of an evenly filled plate ring. The points from (b − w) + a·s outward lie
/// evenly across that strip (noise spreads them both ways alike), so their least-squares line
/// is the strip's middle line; b and a follow from it and the strip's inner bound, exactly once
/// that bound lies inside the ring: a few rounds from the first estimate, e = 0. Throws when the
/// strip's inner half holds far fewer points than its outer: a ring thinner than w, or only its
/// edge in view, whose mean is no strip's middle.
LineFit ringEdgeFit(const std::vector<Sample>& band, const std::string& name,
                    const LineFitParams& params) {
  const double w = params.ring_depth_mm;
  Eigen::Vector2d edge = Eigen::Vector2d::Zero();  // (b, a)
  std::vector<Sample> strip;
  Eigen::Matrix2d normal = Eigen::Matrix2d::Identity();
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();
  for (int round = 0; round < 4; ++round) {
    strip.clear();
    for (const auto& p : band) {
      const double r = p.e - (edge[0] + edge[1] * p.s);
      if (r > -w && r <= params.side_tolerance_mm) strip.push_back(p);
    }
    if (strip.size() < 8) return {};
    normal.setZero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (const auto& p : strip) {
      const Eigen::Vector2d row(1.0, p.s);
      normal += row * row.transpose();
      rhs += p.e * row;
    }
    if (std::abs(normal.determinant()) < 1e-12) return {};
    mid = normal.ldlt().solve(rhs);
    edge = 2.0 * mid - Eigen::Vector2d(edge[0] - w, edge[1]);
  }
  LineFit fit;
  std::size_t inner = 0;
  double sum_r2 = 0.0;
  fit.s_min = std::numeric_limits<double>::infinity();
  fit.s_max = -std::numeric_limits<double>::infinity();
  for (const auto& p : strip) {
    const double r = p.e - (mid[0] + mid[1] * p.s);
    sum_r2 += r * r;
    inner += p.e < edge[0] + edge[1] * p.s - 0.5 * w;
    fit.s_min = std::min(fit.s_min, p.s);
    fit.s_max = std::max(fit.s_max, p.s);
  }
  const auto n = static_cast<double>(strip.size());
  const auto in = static_cast<double>(inner);
  if (in < 0.6 * (n - in) - 4.0 * std::sqrt(n)) {
    throw Error("corners", "the " + name + " side's plate ring is not seen evenly over its outer " +
                               std::to_string(static_cast<int>(w)) + " mm (" +
                               std::to_string(inner) + " of " + std::to_string(strip.size()) +
                               " points in its inner half): its outer edge cannot be told");
  }
  // The strip's spread is w²/12 about its middle line, the rest is noise; b moves twice
  // as much as that line.
  const double var = sum_r2 / (n - 2.0);
  fit.ok = true;
  fit.x = edge;
  fit.cov = 4.0 * var * normal.inverse();
  fit.inliers = strip.size();
  fit.rms_mm = std::sqrt(std::max(0.0, var - w * w / 12.0));
  refineRingEdge(strip, params, w, fit);
  return fit;
}

/// Median gap between neighbouring samples along a side: the boundary's point spacing.
double alongSpacing(const std::vector<Sample>& samples) {
  if (samples.size() < 2) return 0.0;
  std::vector<double> s(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) s[i] = samples[i].s;
  std::sort(s.begin(), s.end());
  std::vector<double> gaps(s.size() - 1);
  for (std::size_t i = 0; i + 1 < s.size(); ++i) gaps[i] = s[i + 1] - s[i];
  return median(gaps);
}

/// A side's wall further off the face: the densest strip across the side among
/// `candidates`, then the robust plane through that strip.
LineFit farWallFit(const std::vector<Sample>& candidates, const LineFitParams& params) {
  if (candidates.size() < params.min_wall_points) return {};
  const double bin_mm = 0.5 * params.side_tolerance_mm;
  const double e_min = -params.side_tolerance_mm;
  const auto bins = static_cast<std::size_t>((params.fallback_search_mm - e_min) / bin_mm) + 1;
  std::vector<std::size_t> count(bins, 0);
  for (const auto& p : candidates) {
    ++count[std::min(bins - 1, static_cast<std::size_t>((p.e - e_min) / bin_mm))];
  }
  const auto densest =
      static_cast<double>(std::max_element(count.begin(), count.end()) - count.begin());
  const double centre = e_min + (densest + 0.5) * bin_mm;
  std::vector<Sample> strip;
  for (const auto& p : candidates) {
    if (std::abs(p.e - centre) <= params.side_tolerance_mm) strip.push_back(p);
  }
  if (strip.size() < params.min_wall_points) return {};
  return robustFit(strip, true, params.irls_iterations);
}

std::array<SideFrame, 4> sidesFromCorners(const std::array<Eigen::Vector2d, 4>& corners) {
  std::array<SideFrame, 4> sides;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d& a = corners[k];
    const Eigen::Vector2d& b = corners[(k + 1) % 4];
    SideFrame& side = sides[k];
    side.origin = 0.5 * (a + b);
    side.half_length_mm = 0.5 * (b - a).norm();
    side.along = (b - a).normalized();
    side.outward = Eigen::Vector2d(side.along.y(), -side.along.x());
  }
  return sides;
}

/// The plan line n·p = r of side fit (c, a).
std::pair<Eigen::Vector2d, double> planLine(const SideFrame& side, const Eigen::Vector2d& x) {
  const Eigen::Vector2d n = side.outward - x[1] * side.along;
  return {n, x[0] + n.dot(side.origin)};
}

Eigen::Vector2d intersect(const SideFrame& s1, const Eigen::Vector2d& x1, const SideFrame& s2,
                          const Eigen::Vector2d& x2) {
  const auto [n1, r1] = planLine(s1, x1);
  const auto [n2, r2] = planLine(s2, x2);
  Eigen::Matrix2d m;
  m.row(0) = n1.transpose();
  m.row(1) = n2.transpose();
  return m.inverse() * Eigen::Vector2d(r1, r2);
}

/// The first estimate: the minimum-area rectangle's directions, with robust offsets.
std::array<Eigen::Vector2d, 4> initialCorners(const std::vector<Eigen::Vector2d>& boundary) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : boundary) mean += p;
  mean /= static_cast<double>(boundary.size());
  std::vector<cv::Point2f> pts;
  pts.reserve(boundary.size());
  for (const auto& p : boundary) {
    pts.emplace_back(static_cast<float>(p.x() - mean.x()), static_cast<float>(p.y() - mean.y()));
  }
  const cv::RotatedRect rect = cv::minAreaRect(pts);
  std::array<cv::Point2f, 4> v;
  rect.points(v.data());
  Eigen::Vector2d e0(v[1].x - v[0].x, v[1].y - v[0].y);
  Eigen::Vector2d e1(v[2].x - v[1].x, v[2].y - v[1].y);
  e0.normalize();
  e1.normalize();
  // u is the rectangle edge nearest the frame's x axis (the section's long side).
  Eigen::Vector2d u = std::abs(e0.x()) >= std::abs(e1.x()) ? e0 : e1;
  if (u.x() < 0.0) u = -u;
  const Eigen::Vector2d w(-u.y(), u.x());
  std::vector<double> pu(boundary.size());
  std::vector<double> pw(boundary.size());
  for (std::size_t i = 0; i < boundary.size(); ++i) {
    pu[i] = u.dot(boundary[i] - mean);
    pw[i] = w.dot(boundary[i] - mean);
  }
  const double u0 = quantile(pu, 0.005);
  const double u1 = quantile(pu, 0.995);
  const double w0 = quantile(pw, 0.005);
  const double w1 = quantile(pw, 0.995);
  return {mean + u0 * u + w0 * w, mean + u1 * u + w0 * w, mean + u1 * u + w1 * w,
          mean + u0 * u + w1 * w};
}

void validate(const CornerInput& input, const LineFitParams& params) {
  const auto& boundary = input.outer_boundary_mm;
  if (boundary.size() < 16) {
    throw Error("corners", "face does not have four sides: only " +
                               std::to_string(boundary.size()) + " outer boundary points");
  }
  if (params.band_near_mm < 0.0 || params.band_far_mm <= params.band_near_mm ||
      params.side_tolerance_mm <= 0.0 || params.corner_margin_mm < 0.0 ||
      params.fallback_band_far_mm < params.band_far_mm || params.fallback_search_mm < 0.0 ||
      params.fallback_sigma_mm < 0.0) {
    throw Error("corners", "invalid line-fit parameters (band, tolerance, margin or fallback)");
  }
  if (std::abs(input.plane.normal.dot(input.frame.z_axis)) < 0.5) {
    throw Error("corners", "face plane is not across the frame's z axis");
  }
}

/// Wall candidates once, out to the fallback band: plan position (in e, s) and height
/// above the face plane.
std::vector<Sample> wallCandidates(const CornerInput& input, const LineFitParams& params) {
  std::vector<Sample> wall_points;
  if (input.cloud == nullptr) return wall_points;
  const Cloud& cloud = *input.cloud;
  const auto take = [&](std::size_t i) {
    const Eigen::Vector3d p = cloud.world(i);
    const double h = input.plane.signedDistance(p);
    if (std::abs(h) < params.band_near_mm || std::abs(h) > params.fallback_band_far_mm) return;
    if (input.body_side != 0 && h * input.body_side < 0.0) return;
    const Eigen::Vector2d q = input.frame.toPlan(p);
    wall_points.push_back({q.x(), q.y(), h});
  };
  const std::size_t total = input.wall_indices.empty() ? cloud.size() : input.wall_indices.size();
  const std::size_t read = std::min(total, std::max<std::size_t>(1, params.max_wall_points));
  for (std::size_t k = 0; k < read; ++k) {
    const std::size_t j = read == total ? k : k * total / read;
    if (input.wall_indices.empty()) {
      take(j);
      continue;
    }
    const auto i = input.wall_indices[j];
    if (i >= cloud.size()) throw Error("corners", "wall index out of range");
    take(i);
  }
  return wall_points;
}

/// What the sides are fitted to, in plan coordinates (e = x, s = y) and height.
struct Candidates {
  std::vector<Sample> boundary;  ///< h = 0
  std::vector<Sample> wall;      ///< out to the fallback band
  std::vector<Sample> near;      ///< the wall candidates within band_far_mm
  std::vector<Sample> face;      ///< the face's points (h = 0), when given
  bool all_points = false;       ///< no wall planes given: every band point is a candidate
};

/// The points of `plan` within `inward` .. `outward` across the side and `usable` along it
/// from its middle, in the side's frame.
std::vector<Sample> sideBand(const std::vector<Sample>& plan, const SideFrame& side, double usable,
                             double inward, double outward) {
  std::vector<Sample> out;
  for (const auto& p : plan) {
    const Eigen::Vector2d d = Eigen::Vector2d(p.e, p.s) - side.origin;
    const double e = side.outward.dot(d);
    const double s = side.along.dot(d);
    if (e >= -inward && e <= outward && std::abs(s) <= usable) out.push_back({e, s, p.h});
  }
  return out;
}

/// The share of the side's usable length that the successful fits cover.
double coverage(const LineFit& edge_fit, const LineFit& wall_fit, double usable) {
  double s_min = std::numeric_limits<double>::infinity();
  double s_max = -std::numeric_limits<double>::infinity();
  for (const LineFit* f : std::array<const LineFit*, 2>{&edge_fit, &wall_fit}) {
    if (!f->ok) continue;
    s_min = std::min(s_min, f->s_min);
    s_max = std::max(s_max, f->s_max);
  }
  return usable > 0.0 && s_max > s_min ? (s_max - s_min) / (2.0 * usable) : 0.0;
}

/// One side's line (c, a) with its covariance, and the figures the result reports.
struct SideLine {
  Eigen::Vector2d line = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();
  bool used_wall = false;
  std::size_t support = 0;
  double rms_mm = 0.0;
};

/// The boundary and wall estimates fused by their covariances, or the one that exists.
SideLine fuseSide(const LineFit& edge_fit, const LineFit& wall_fit, bool far_wall,
                  const std::vector<Sample>& edge, double usable, const std::string& name,
                  const LineFitParams& params, std::vector<std::string>& warnings) {
  SideLine out;
  Eigen::Matrix2d edge_cov = edge_fit.cov;
  const double floor_mm = std::max(params.boundary_floor_mm, 0.5 * alongSpacing(edge));
  edge_cov(0, 0) += floor_mm * floor_mm;
  // The same bias can differ from end to end of the side, which tilts the line.
  if (usable > 0.0) edge_cov(1, 1) += (floor_mm / usable) * (floor_mm / usable);
  if (edge_fit.ok && wall_fit.ok) {
    const Eigen::Matrix2d ie = edge_cov.inverse();
    const Eigen::Matrix2d iw = wall_fit.cov.inverse();
    out.cov = (ie + iw).inverse();
    out.line = out.cov * (ie * edge_fit.x + iw * wall_fit.x);
    const double gap = edge_fit.x[0] - wall_fit.x[0];
    if (std::abs(gap) > params.max_boundary_gap_mm) {
      warnings.push_back("corners: the " + name + " side's boundary and side wall differ by " +
                         std::to_string(gap) + " mm");
    }
  } else if (wall_fit.ok) {
    out.cov = wall_fit.cov;
    out.line = wall_fit.x;
    if (far_wall) {
      out.cov(0, 0) += params.fallback_sigma_mm * params.fallback_sigma_mm;
      warnings.push_back("corners: the " + name +
                         " side has too little boundary or side wall near the face; its "
                         "line is its side wall up to " +
                         std::to_string(static_cast<int>(params.fallback_band_far_mm)) +
                         " mm off the face, extrapolated (lower confidence)");
    }
  } else {
    out.cov = edge_cov;
    out.line = edge_fit.x;
  }
  out.used_wall = wall_fit.ok;
  out.support = (edge_fit.ok ? edge_fit.inliers : 0) + (wall_fit.ok ? wall_fit.inliers : 0);
  out.rms_mm = wall_fit.ok ? wall_fit.rms_mm : edge_fit.rms_mm;
  return out;
}

/// A face's plate ring ends at its outer wall: a wall well inside the ring's edge is an inner
/// plate surface taken for the outer one, and the side cannot be trusted.
void checkRingWithinWall(const LineFit& ring_fit, const LineFit& wall_fit, const std::string& name,
                         const LineFitParams& params) {
  if (!ring_fit.ok || !wall_fit.ok) return;
  const double gap = ring_fit.x[0] - wall_fit.x[0];
  if (std::abs(gap) <= params.max_boundary_gap_mm) return;
  throw Error("corners", "the " + name + " side's plate ring ends " +
                             std::to_string(static_cast<int>(std::lround(gap))) +
                             " mm beyond its side wall: the wall seen is not the outer one");
}

/// Side k's line from the boundary and the wall near the face, or from its wall further
/// off when those cover too little of it.
SideLine fitSide(const SideFrame& side, std::size_t k, bool first_pass, const Candidates& points,
                 const LineFitParams& params, std::vector<std::string>& warnings) {
  const double margin = std::min(params.corner_margin_mm, 0.2 * 2.0 * side.half_length_mm);
  const double usable = side.half_length_mm - margin;
  // The first, boundary-based estimate can be far off the wall (a sparse or
  // rasterised boundary): search the walls wider on the first pass.
  const double wall_out = first_pass ? params.outward_search_mm : params.side_tolerance_mm;
  const bool ring = !points.face.empty();
  const std::vector<Sample> edge =
      ring ? sideBand(points.face, side, usable, params.side_tolerance_mm + params.ring_depth_mm,
                      params.side_tolerance_mm)
           : sideBand(points.boundary, side, usable, params.side_tolerance_mm,
                      params.side_tolerance_mm);
  // Without wall planes every band point is a candidate, inner plate surfaces seen
  // through the open end too: those lie inside the boundary, the outer wall outside.
  const double wall_in = points.all_points ? params.side_tolerance_mm : wall_out;
  const std::vector<Sample> wall = sideBand(points.near, side, usable, wall_in, wall_out);

  const std::string name = kSideNames[k];
  LineFit edge_fit =
      ring ? ringEdgeFit(edge, name, params) : robustFit(edge, false, params.irls_iterations);
  LineFit wall_fit = wall.size() >= params.min_wall_points
                         ? robustFit(wall, true, params.irls_iterations)
                         : LineFit{};
  if (ring && !first_pass) checkRingWithinWall(edge_fit, wall_fit, name, params);
  // Too little near the face: the side's wall further off, alone (a short stub of
  // boundary would only pull it).
  bool far_wall = false;
  if (coverage(edge_fit, wall_fit, usable) < params.min_coverage) {
    const LineFit far_fit = farWallFit(
        sideBand(points.wall, side, usable, params.side_tolerance_mm, params.fallback_search_mm),
        params);
    if (far_fit.ok && far_fit.s_max - far_fit.s_min >= params.min_coverage * 2.0 * usable) {
      edge_fit = LineFit{};
      wall_fit = far_fit;
      far_wall = true;
    }
  }
  if (!edge_fit.ok && !wall_fit.ok) {
    throw Error("corners",
                "face does not have four sides: no line found along the " + name + " side");
  }
  const double covered = coverage(edge_fit, wall_fit, usable);
  if (covered < params.min_coverage) {
    throw Error("corners", "face does not have four sides: the " + name + " side is covered " +
                               std::to_string(static_cast<int>(100.0 * covered)) +
                               " % of its length");
  }
  // A ring fit's uncertainty is its own; the floor for a boundary's spacing does not apply.
  return fuseSide(edge_fit, wall_fit, far_wall, ring ? std::vector<Sample>{} : edge, usable, name,
                  params, warnings);
}

/// Corner k, where sides k − 1 and k meet, with its uncertainty J·C·Jᵀ (a numerical
/// Jacobian of the intersection over (c, a) of both lines); warns when it is not square.
Corner cornerAt(std::size_t k, const std::array<SideFrame, 4>& sides,
                const std::array<SideLine, 4>& lines, const std::array<Eigen::Vector2d, 4>& corners,
                const CornerInput& input, std::vector<std::string>& warnings) {
  const std::size_t prev = (k + 3) % 4;
  Eigen::Matrix<double, 2, 4> jac;
  const std::array<double, 2> step = {1e-3, 1e-6};
  for (int j = 0; j < 4; ++j) {
    Eigen::Vector2d x1 = lines[prev].line;
    Eigen::Vector2d x2 = lines[k].line;
    const auto jj = static_cast<Eigen::Index>(j % 2);
    const double h = step[static_cast<std::size_t>(j % 2)];
    (j < 2 ? x1 : x2)[jj] += h;
    jac.col(j) = (intersect(sides[prev], x1, sides[k], x2) - corners[k]) / h;
  }
  Eigen::Matrix4d cov = Eigen::Matrix4d::Zero();
  cov.topLeftCorner<2, 2>() = lines[prev].cov;
  cov.bottomRightCorner<2, 2>() = lines[k].cov;
  const Eigen::Matrix2d corner_cov = jac * cov * jac.transpose();
  Corner corner;
  corner.plan_mm = corners[k];
  corner.position_mm = liftToPlane(input.frame, input.plane, corners[k]);
  corner.uncertainty_mm = std::sqrt(std::max(corner_cov.trace(), 0.0));
  const Eigen::Vector2d a = (corners[prev] - corners[k]).normalized();
  const Eigen::Vector2d b = (corners[(k + 1) % 4] - corners[k]).normalized();
  const double angle_deg = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  if (std::abs(angle_deg - 90.0) > 5.0) {
    warnings.push_back("corners: " + std::string(cornerLabel(kCornerNames[k])) + " is " +
                       std::to_string(angle_deg) + " degrees, not square");
  }
  return corner;
}

}  // namespace

CornerResult lineFitCorners(const CornerInput& input, const LineFitParams& params) {
  const Stopwatch watch;
  validate(input, params);
  const auto& boundary = input.outer_boundary_mm;
  Candidates points;
  points.all_points = input.cloud != nullptr && input.wall_indices.empty();
  points.wall = wallCandidates(input, params);
  // The side loops read only what lies within band_far_mm; the fallback reads all.
  for (const auto& p : points.wall)
    if (std::abs(p.h) <= params.band_far_mm) points.near.push_back(p);
  points.boundary.reserve(boundary.size());
  for (const auto& p : boundary) points.boundary.push_back({p.x(), p.y(), 0.0});
  if (input.face_points_mm != nullptr) {
    points.face.reserve(input.face_points_mm->size());
    for (const auto& p : *input.face_points_mm) points.face.push_back({p.x(), p.y(), 0.0});
  }

  CornerResult result;
  std::array<Eigen::Vector2d, 4> corners = initialCorners(boundary);
  std::array<SideFrame, 4> sides;
  std::array<SideLine, 4> lines;
  std::vector<std::string> warnings;
  // Two passes: the second starts from the first's corners, so the side bands are
  // centred on the true sides even when the first rectangle was off.
  for (int pass = 0; pass < 2; ++pass) {
    sides = sidesFromCorners(corners);
    warnings.clear();
    for (std::size_t k = 0; k < 4; ++k) {
      lines[k] = fitSide(sides[k], k, pass == 0, points, params, warnings);
    }
    for (std::size_t k = 0; k < 4; ++k) {
      const std::size_t prev = (k + 3) % 4;
      corners[k] = intersect(sides[prev], lines[prev].line, sides[k], lines[k].line);
    }
  }

  const auto used_wall = [](const SideLine& l) { return l.used_wall; };
  const bool all_walls = std::all_of(lines.begin(), lines.end(), used_wall);
  const bool any_wall = std::any_of(lines.begin(), lines.end(), used_wall);
  result.method = all_walls  ? "linefit(walls+boundary)"
                  : any_wall ? "linefit(partial walls)"
                             : "linefit(boundary)";
  if (!any_wall && input.cloud != nullptr) {
    warnings.push_back("corners: no side-wall points near the face; sides from the boundary only");
  } else if (any_wall && !all_walls) {
    warnings.push_back("corners: some sides have no side-wall points near the face");
  }
  double sum_rms2 = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    result.side_support[k] = lines[k].support;
    sum_rms2 += lines[k].rms_mm * lines[k].rms_mm;
    result.corners[k] = cornerAt(k, sides, lines, corners, input, warnings);
  }
  result.rms_mm = std::sqrt(sum_rms2 / 4.0);
  result.points_used = boundary.size() + points.wall.size();
  result.warnings = std::move(warnings);
  result.elapsed_ms = watch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
