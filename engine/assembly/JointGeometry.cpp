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

// The scatter b of the cells' means that their std/√n does not hold (per-cell bias from the
// scan geometry, measured 0.1–0.2 mm on sparse faces whose faces mate within 0.02 mm): the b
// that gives the residuals of the field about its least-squares plane, over u² + b², the
// median of χ²(1). A median: a local bump or a wedge under a few cells does not enter it.
double cellScatterMm(const std::vector<CombinedCell>& field,
                     const std::vector<std::size_t>& cells) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cells.size());
  for (const std::size_t i : cells)
    pts.emplace_back(field[i].seat_mm.x(), field[i].seat_mm.y(), field[i].d_mm);
  const Eigen::Vector3d plane = fitHeightPlane(pts);
  std::vector<std::pair<double, double>> res;  // r², u²
  res.reserve(cells.size());
  double hi = 0.0;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const double r = pts[k].z() - (plane.x() * pts[k].x() + plane.y() * pts[k].y() + plane.z());
    const double u = field[cells[k]].uncertainty_mm;
    res.emplace_back(r * r, u * u);
    hi = std::max(hi, std::abs(r));
  }
  constexpr double kMedianChi2 = 0.454936;
  const auto median_z2 = [&](double b) {
    std::vector<double> z2;
    z2.reserve(res.size());
    for (const auto& [r2, u2] : res) {
      const double var = u2 + b * b;
      z2.push_back(var > 0.0 ? r2 / var
                             : (r2 > 0.0 ? std::numeric_limits<double>::infinity() : 0.0));
    }
    return percentile(std::move(z2), 0.5);
  };
  if (median_z2(0.0) <= kMedianChi2) return 0.0;
  // That bias comes with the range noise (about σ_v·σ_h / steel width), so it is capped at a
  // multiple of the cells' own median std/√n (measured up to 1.8 on sparse faces): a gap's
  // shape under noiseless or very certain cells is not taken for scatter.
  constexpr double kMaxScatterOverUncertainty = 2.5;
  std::vector<double> u;
  u.reserve(cells.size());
  for (const std::size_t i : cells) u.push_back(field[i].uncertainty_mm);
  hi = std::min(hi, kMaxScatterOverUncertainty * percentile(std::move(u), 0.5));
  if (median_z2(hi) > kMedianChi2) return hi;
  double lo = 0.0;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (median_z2(mid) > kMedianChi2 ? lo : hi) = mid;
  }
  return hi;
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
  for (const CombinedCell& c :
       combinedField(base, base_seat, next, next_seat, next_to_base, params)) {
    const HeightCell& cell = base.height_grid.cells[c.base_cell];
    GapCell g;
    g.ix = cell.ix;
    g.iy = cell.iy;
    g.plan_mm = cell.centroid_mm;
    g.gap_mm = plane_at(c.seat_mm) - c.d_mm;
    g.uncertainty_mm = c.uncertainty_mm;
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
