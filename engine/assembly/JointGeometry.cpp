// Joint geometry after seating (issue 13). Flatness is taken about the least-squares plane
// of the cell means rather than the face's fitted plane: that plane was fitted to points,
// whose density varies with the stations, so it leans toward the densest cells.
#include "engine/assembly/JointGeometry.h"

#include "engine/assembly/HeightPlane.h"

#include <algorithm>
#include <cmath>

namespace towerscan::engine {
namespace {

double percentile(std::vector<double> v, double share) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::lround(share * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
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
