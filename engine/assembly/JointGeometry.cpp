// Joint geometry after seating (issue 13). Flatness is taken about the least-squares plane
// of the cell means rather than the face's fitted plane: that plane was fitted to points,
// whose density varies with the stations, so it leans toward the densest cells.
#include "engine/assembly/JointGeometry.h"

#include "engine/assembly/HeightPlane.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

namespace towerscan::engine {
namespace {

double percentile(std::vector<double> v, double share) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::lround(share * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The b in [0, hi] that makes the median of r² / (u² + b²) that of χ²(1); hi when even it
// leaves the median above.
double scatterBeyondMm(const std::vector<double>& r, const std::vector<double>& u, double hi) {
  constexpr double kMedianChi2 = 0.454936;
  const auto median_z2 = [&](double b) {
    std::vector<double> z2;
    z2.reserve(r.size());
    for (std::size_t k = 0; k < r.size(); ++k) {
      const double var = u[k] * u[k] + b * b;
      const double r2 = r[k] * r[k];
      z2.push_back(var > 0.0 ? r2 / var
                             : (r2 > 0.0 ? std::numeric_limits<double>::infinity() : 0.0));
    }
    return percentile(std::move(z2), 0.5);
  };
  if (median_z2(0.0) <= kMedianChi2) return 0.0;
  if (median_z2(hi) > kMedianChi2) return hi;
  double lo = 0.0;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (median_z2(mid) > kMedianChi2 ? lo : hi) = mid;
  }
  return hi;
}

// The scatter b of the cells' means that their std/√n (u) does not hold (per-cell bias from the
// scan geometry, measured 0.1–0.2 mm on sparse faces whose faces mate within 0.02 mm), from
// their residuals r about a fit: the b that makes r² / (u² + b²) have the median of χ²(1). A
// median: a local bump or a wedge under a few cells does not enter it.
double scatterAboutMm(const std::vector<double>& r, const std::vector<double>& u) {
  double hi = 0.0;
  for (const double x : r) hi = std::max(hi, std::abs(x));
  // That bias comes with the range noise (about σ_v·σ_h / steel width), so it is capped at a
  // multiple of the cells' own median std/√n (measured up to 1.8 on sparse faces): a gap's
  // shape under noiseless or very certain cells is not taken for scatter.
  constexpr double kMaxScatterOverUncertainty = 2.5;
  return scatterBeyondMm(r, u, std::min(hi, kMaxScatterOverUncertainty * percentile(u, 0.5)));
}

// The scatter about the field's least-squares plane.
double cellScatterMm(const std::vector<CombinedCell>& field,
                     const std::vector<std::size_t>& cells) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cells.size());
  for (const std::size_t i : cells)
    pts.emplace_back(field[i].seat_mm.x(), field[i].seat_mm.y(), field[i].d_mm);
  const Eigen::Vector3d plane = fitHeightPlane(pts);
  std::vector<double> r;
  std::vector<double> u;
  r.reserve(cells.size());
  u.reserve(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    r.push_back(pts[k].z() - (plane.x() * pts[k].x() + plane.y() * pts[k].y() + plane.z()));
    u.push_back(field[cells[k]].uncertainty_mm);
  }
  return scatterAboutMm(r, u);
}

// Monomials x^i·y^j, i + j ≤ degree, by total degree (a lower degree's terms come first), of
// plan coordinates scaled to about [-1, 1] for conditioning.
struct PolyBasis {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d half = Eigen::Vector2d::Ones();
  static Eigen::Index terms(int degree) { return (degree + 1) * (degree + 2) / 2; }
  [[nodiscard]] Eigen::VectorXd at(const Eigen::Vector2d& q, int degree) const {
    const Eigen::Vector2d t = (q - centre).cwiseQuotient(half);
    Eigen::VectorXd phi(terms(degree));
    Eigen::Index k = 0;
    for (int total = 0; total <= degree; ++total)
      for (int j = 0; j <= total; ++j) phi(k++) = std::pow(t.x(), total - j) * std::pow(t.y(), j);
    return phi;
  }
};

struct PolyFit {
  int degree = 0;
  Eigen::VectorXd coef;
  Eigen::MatrixXd covariance;
  double chi2 = 0.0;
  [[nodiscard]] double value(const Eigen::VectorXd& phi) const { return phi.dot(coef); }
  [[nodiscard]] double sigma(const Eigen::VectorXd& phi) const {
    return std::sqrt(std::max(0.0, phi.dot(covariance * phi)));
  }
};

// Weighted least squares of d on the first terms of phi (rows), weights 1/var.
PolyFit fitPoly(const std::vector<Eigen::VectorXd>& phi, const std::vector<double>& d,
                const std::vector<double>& var, const std::vector<std::size_t>& rows, int degree) {
  const Eigen::Index p = PolyBasis::terms(degree);
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(p);
  for (const std::size_t k : rows) {
    const Eigen::VectorXd f = phi[k].head(p);
    normal.selfadjointView<Eigen::Lower>().rankUpdate(f, 1.0 / var[k]);
    rhs += f * (d[k] / var[k]);
  }
  normal = normal.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
  PolyFit fit;
  fit.degree = degree;
  fit.coef = ldlt.solve(rhs);
  fit.covariance = ldlt.solve(Eigen::MatrixXd::Identity(p, p));
  for (const std::size_t k : rows) {
    const double r = d[k] - phi[k].head(p).dot(fit.coef);
    fit.chi2 += r * r / var[k];
  }
  return fit;
}

}  // namespace

std::size_t cellPointFloor(const HeightGrid& grid, const JointParams& params) {
  std::vector<double> counts;
  for (const HeightCell& cell : grid.cells)
    if (cell.count >= params.min_cell_points) counts.push_back(cell.count);
  if (counts.empty()) return params.min_cell_points;
  const double floor = std::ceil(params.min_cell_share * percentile(counts, 0.5));
  return std::max(params.min_cell_points, static_cast<std::size_t>(floor));
}

std::vector<CombinedCell> combinedField(const FaceAnalysis& base, const SeatFrame& base_seat,
                                        const FaceAnalysis& next, const SeatFrame& next_seat,
                                        const Eigen::Isometry3d& next_to_base,
                                        const JointParams& params) {
  const std::size_t base_floor = cellPointFloor(base.height_grid, params);
  const std::size_t next_floor = cellPointFloor(next.height_grid, params);
  std::vector<CombinedCell> out;
  const Eigen::Isometry3d base_to_next = next_to_base.inverse();
  const auto& cells = base.height_grid.cells;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const HeightCell& cell = cells[k];
    const Eigen::Vector2d q = base_seat.planToSeat(base, cell.centroid_mm);
    const Eigen::Vector3d in_next = base_to_next * Eigen::Vector3d(q.x(), q.y(), 0.0);
    const HeightCell* other = next.height_grid.find(next_seat.seatToPlan(next, in_next.head<2>()));
    if (other == nullptr) continue;
    CombinedCell c;
    c.base_cell = k;
    c.seat_mm = q;
    // N+1's lower face heights are along its "up" normal, into its body: what protrudes
    // below its plane is −h.
    c.d_mm = cell.mean_mm - other->mean_mm;
    c.uncertainty_mm = std::hypot(cell.uncertaintyMm(), other->uncertaintyMm());
    c.enough_points = cell.count >= base_floor && other->count >= next_floor;
    out.push_back(c);
  }
  return out;
}

// Why a smooth model: an end face is a milled or welded plate, stiff over far more than a
// 100 mm cell, so its true height varies smoothly across the section (tilt, bow, propeller
// warp: low-order shapes in plan), while each cell mean carries its own noise and bias. The
// model averages that noise over hundreds of cells; its degree is what the data support (BIC),
// not a shape assumed in advance. A local feature narrower than the model can follow (weld
// spatter, a burr) lies far beyond its noise from it and stays in the map as measured.
SmoothedField smoothField(std::vector<CombinedCell> field, const JointParams& params) {
  SmoothedField out;
  std::vector<std::size_t> usable;
  for (std::size_t i = 0; i < field.size(); ++i)
    if (field[i].enough_points && std::isfinite(field[i].uncertainty_mm)) usable.push_back(i);
  const std::size_t n = usable.size();
  out.model.cells_fitted = n;
  // Three cells per term at least, so BIC has the data to choose from.
  int max_degree = std::max(0, params.field_model_max_degree);
  while (max_degree > 0 && static_cast<std::size_t>(3 * PolyBasis::terms(max_degree)) > n)
    --max_degree;
  if (max_degree < 1) {
    out.cells = std::move(field);
    return out;
  }
  Eigen::AlignedBox2d box;
  for (const std::size_t i : usable) box.extend(field[i].seat_mm);
  PolyBasis basis;
  basis.centre = box.center();
  basis.half = (0.5 * box.sizes()).cwiseMax(1.0);
  std::vector<Eigen::VectorXd> phi;
  std::vector<double> d;
  std::vector<double> u;
  for (const std::size_t i : usable) {
    phi.push_back(basis.at(field[i].seat_mm, max_degree));
    d.push_back(field[i].d_mm);
    u.push_back(field[i].uncertainty_mm);
  }
  // Noiseless cells (hand-built faces) get a variance of (1 nm)², not a division by zero.
  constexpr double kVarFloor = 1e-12;
  std::vector<bool> off(n, false);
  PolyFit best;
  double s = 0.0;
  for (int iteration = 0; iteration < 10; ++iteration) {
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < n; ++k)
      if (!off[k]) rows.push_back(k);
    std::vector<double> var(n);
    for (std::size_t k = 0; k < n; ++k) var[k] = u[k] * u[k] + kVarFloor;
    // The scatter beyond std/√n about the richest model: it holds no shape of the field.
    const PolyFit rich = fitPoly(phi, d, var, rows, max_degree);
    std::vector<double> r;
    std::vector<double> ur;
    for (const std::size_t k : rows) {
      r.push_back(d[k] - rich.value(phi[k].head(PolyBasis::terms(max_degree))));
      ur.push_back(u[k]);
    }
    s = scatterAboutMm(r, ur);
    for (std::size_t k = 0; k < n; ++k) var[k] += s * s;
    double best_bic = std::numeric_limits<double>::infinity();
    const double log_n = std::log(static_cast<double>(rows.size()));
    for (int degree = 1; degree <= max_degree; ++degree) {
      PolyFit fit = fitPoly(phi, d, var, rows, degree);
      const double bic = fit.chi2 + static_cast<double>(PolyBasis::terms(degree)) * log_n;
      if (bic < best_bic) {
        best_bic = bic;
        best = std::move(fit);
      }
    }
    std::vector<bool> now(n, false);
    std::size_t outliers = 0;
    const Eigen::Index p = PolyBasis::terms(best.degree);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::VectorXd f = phi[k].head(p);
      const double sigma = std::sqrt(var[k] + std::pow(best.sigma(f), 2));
      now[k] = std::abs(d[k] - best.value(f)) > params.field_residual_sigmas * sigma;
      outliers += now[k];
    }
    if (static_cast<double>(outliers) >
            params.field_model_max_outlier_share * static_cast<double>(n) ||
        n - outliers < static_cast<std::size_t>(3 * p)) {
      out.cells = std::move(field);
      return out;
    }
    if (now == off) break;
    off = std::move(now);
  }
  out.model.degree = best.degree;
  out.model.scatter_mm = s;
  const Eigen::Index p = PolyBasis::terms(best.degree);
  for (std::size_t k = 0; k < n; ++k) {
    if (off[k]) {
      ++out.model.cells_as_measured;
      continue;
    }
    CombinedCell& c = field[usable[k]];
    const Eigen::VectorXd f = phi[k].head(p);
    c.d_mm = best.value(f);
    c.uncertainty_mm = best.sigma(f);
    c.modelled = true;
  }
  out.cells = std::move(field);
  return out;
}

FieldRest restOnField(const std::vector<CombinedCell>& field, const Eigen::Vector2d& centre,
                      const JointParams& params) {
  // Only cells known to better than a third of the contact gap carry N+1, each at d − k·u:
  // the hull of noisy means rests on their noise peaks, lifting N+1 by a few sigma.
  std::vector<std::size_t> certain;
  std::vector<std::size_t> usable;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (!field[i].enough_points) continue;
    usable.push_back(i);
    if (field[i].uncertainty_mm <= params.contact_gap_mm / 3.0) certain.push_back(i);
  }
  const auto lifted = [&](std::size_t i) {
    return field[i].d_mm - params.support_sigmas * field[i].uncertainty_mm;
  };
  const auto facetOn = [&](const std::vector<std::size_t>& cells) {
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(cells.size());
    for (const std::size_t i : cells)
      pts.emplace_back(field[i].seat_mm.x(), field[i].seat_mm.y(), lifted(i));
    SupportFacet f = supportFacet(pts, centre);
    for (auto& k : f.cells) k = cells[k];
    return f;
  };
  FieldRest rest;
  std::optional<SupportFacet> facet;
  if (certain.size() >= 3) {
    try {
      facet = facetOn(certain);
    } catch (const Error&) {
      facet.reset();  // the certain cells do not surround the centre
    }
  }
  if (!facet) {
    rest.on_certain_cells = false;
    facet = facetOn(usable);
  }
  const std::vector<std::size_t>& cells = rest.on_certain_cells ? certain : usable;
  // Plane on plane, N+1 touches the highest cell; the facet's cells lie below that rest by
  // their noise on a flat field, by the gap's shape on a real wedge, warp or bump.
  std::size_t top = cells.front();
  double scale = 0.0;
  for (const std::size_t i : cells) {
    if (lifted(i) > lifted(top)) top = i;
    scale = std::max(scale, std::abs(lifted(i)));
  }
  rest.cell_scatter_mm = cellScatterMm(field, cells);
  const double b2 = rest.cell_scatter_mm * rest.cell_scatter_mm;
  for (const std::size_t i : facet->cells) {
    const double below = lifted(top) - lifted(i);
    const double sigma =
        std::sqrt(field[i].uncertainty_mm * field[i].uncertainty_mm +
                  field[top].uncertainty_mm * field[top].uncertainty_mm + 2.0 * b2);
    if (below <= 1e-9 * (1.0 + scale)) continue;
    rest.depth_sigmas = std::max(
        rest.depth_sigmas, sigma > 0.0 ? below / sigma : std::numeric_limits<double>::infinity());
  }
  if (params.plane_rest_sigmas >= 0.0 && rest.depth_sigmas <= params.plane_rest_sigmas) {
    rest.kind = RestKind::PlaneOnPlane;
    rest.plane.offset_mm = lifted(top);
    rest.plane.cells = {top, top, top};
  } else {
    rest.kind = RestKind::Facet;
    rest.plane = *facet;
  }
  return rest;
}

FaceQuality faceQuality(const FaceAnalysis& face, const JointParams& params) {
  FaceQuality q;
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> uncertainty;
  const std::size_t floor = cellPointFloor(face.height_grid, params);
  for (const HeightCell& cell : face.height_grid.cells) {
    if (cell.count < floor) continue;
    const Eigen::Vector2d c = cell.centroid_mm;
    pts.emplace_back(c.x(), c.y(), cell.mean_mm);
    uncertainty.push_back(cell.uncertaintyMm());
  }
  q.cells = pts.size();
  if (pts.size() >= 3) {
    const Eigen::Vector3d plane = fitHeightPlane(pts);
    std::vector<double> residuals;
    double ss = 0.0;
    for (const auto& p : pts) {
      const double r = p.z() - (plane.x() * p.x() + plane.y() * p.y() + plane.z());
      residuals.push_back(r);
      ss += r * r;
    }
    q.flatness_rms_mm = std::sqrt(ss / static_cast<double>(pts.size()));
    q.flatness_peak_to_valley_mm = percentile(residuals, 0.99) - percentile(residuals, 0.01);
    q.median_cell_uncertainty_mm = percentile(uncertainty, 0.5);
    q.max_cell_uncertainty_mm = *std::max_element(uncertainty.begin(), uncertainty.end());
  }
  const Eigen::Vector3d n = face.plane.normal.normalized();
  const Eigen::Vector3d axis = face.frame.z_axis.normalized();
  const Eigen::Vector3d across = n - n.dot(axis) * axis;
  q.perpendicularity_mrad = std::atan2(across.norm(), std::abs(n.dot(axis))) * 1e3;
  if (across.norm() > 0.0) {
    const Eigen::Vector3d t = across.normalized();
    const double extent = std::abs(face.length_mm * t.dot(face.frame.x_axis)) +
                          std::abs(face.width_mm * t.dot(face.frame.y_axis));
    q.perpendicularity_mm = std::tan(q.perpendicularity_mrad * 1e-3) * extent;
  }
  return q;
}

JointGeometry jointGeometry(const FaceAnalysis& base, const SeatFrame& base_seat,
                            const FaceAnalysis& next, const SeatFrame& next_seat,
                            const Eigen::Isometry3d& next_to_base, const JointParams& params) {
  JointGeometry joint;
  joint.upper = faceQuality(base, params);
  joint.lower = faceQuality(next, params);
  joint.contact_gap_mm = params.contact_gap_mm;
  const Eigen::Vector3d m = next_to_base.linear().col(2);
  joint.wedge_mrad = std::atan2(m.head<2>().norm(), m.z()) * 1e3;
  // N+1's lower plane in N's seat coordinates: z = f(x, y).
  const Eigen::Vector3d o = next_to_base.translation();
  const auto plane_at = [&](const Eigen::Vector2d& q) {
    return o.z() - (m.x() * (q.x() - o.x()) + m.y() * (q.y() - o.y())) / m.z();
  };
  bool first = true;
  SmoothedField field =
      smoothField(combinedField(base, base_seat, next, next_seat, next_to_base, params), params);
  joint.field_model = field.model;
  for (const CombinedCell& c : field.cells) {
    const HeightCell& cell = base.height_grid.cells[c.base_cell];
    GapCell g;
    g.ix = cell.ix;
    g.iy = cell.iy;
    g.plan_mm = cell.centroid_mm;
    g.gap_mm = plane_at(c.seat_mm) - c.d_mm;
    g.uncertainty_mm = c.uncertainty_mm;
    g.modelled = c.modelled;
    g.has_verdict = c.enough_points && g.uncertainty_mm <= params.contact_gap_mm / 3.0;
    g.in_contact = g.has_verdict && g.gap_mm <= params.contact_gap_mm;
    (g.has_verdict ? joint.cells_with_verdict : joint.cells_without_verdict)++;
    if (g.in_contact) ++joint.cells_in_contact;
    joint.min_gap_mm = first ? g.gap_mm : std::min(joint.min_gap_mm, g.gap_mm);
    joint.max_gap_mm = first ? g.gap_mm : std::max(joint.max_gap_mm, g.gap_mm);
    first = false;
    joint.gap_map.push_back(g);
  }
  if (joint.cells_with_verdict > 0)
    joint.contact_ratio =
        static_cast<double>(joint.cells_in_contact) / static_cast<double>(joint.cells_with_verdict);
  return joint;
}

}  // namespace towerscan::engine
