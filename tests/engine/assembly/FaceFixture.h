#pragma once
/// Hand-built end faces with known answers: a rectangular plate ring (and optional inner
/// walls) sampled on a regular grid, with a chosen face tilt and height field, placed in a
/// scan frame by a rigid motion, analysed exactly as the pipeline would store it.

#include "engine/core/HeightGrid.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace towerscan::engine::fixture {

struct DesignFace {
  double length_mm = 12600.0;
  double width_mm = 8400.0;
  double plate_mm = 60.0;
  /// More steel (inner walls), design plan frame, mm.
  std::vector<Eigen::AlignedBox2d> walls;
  double spacing_mm = 20.0;
  /// Height of the steel above the face plane, along its normal, mm.
  std::function<double(const Eigen::Vector2d&)> height = [](const Eigen::Vector2d&) { return 0.0; };
  /// The face normal in the design frame is (tilt.x, tilt.y, 1), normalised: a perpendicularity
  /// error of |tilt| rad against the design axis z.
  Eigen::Vector2d tilt = Eigen::Vector2d::Zero();
  /// Each design corner (bottom_left, bottom_right, top_right, top_left of the design frame)
  /// moved in plan by this; the sampled steel stays nominal.
  std::array<Eigen::Vector2d, 4> corner_offsets_mm{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                                   Eigen::Vector2d::Zero(),
                                                   Eigen::Vector2d::Zero()};
  double cell_mm = 100.0;
};

inline bool isSteel(const DesignFace& d, const Eigen::Vector2d& p) {
  const double hx = d.length_mm / 2;
  const double hy = d.width_mm / 2;
  if (std::abs(p.x()) > hx || std::abs(p.y()) > hy) return false;
  if (std::abs(p.x()) >= hx - d.plate_mm || std::abs(p.y()) >= hy - d.plate_mm) return true;
  for (const auto& w : d.walls)
    if (w.contains(p)) return true;
  return false;
}

inline Eigen::Vector3d designNormal(const DesignFace& d) {
  return Eigen::Vector3d(d.tilt.x(), d.tilt.y(), 1.0).normalized();
}

/// A design plan point on the face plane (through the design origin), design frame.
inline Eigen::Vector3d onPlane(const DesignFace& d, const Eigen::Vector2d& p) {
  const Eigen::Vector3d n = designNormal(d);
  return {p.x(), p.y(), -(n.x() * p.x() + n.y() * p.y()) / n.z()};
}

/// Design corners in CornerName order of the design frame, with their offsets.
inline std::array<Eigen::Vector2d, 4> designCorners(const DesignFace& d) {
  const double hx = d.length_mm / 2;
  const double hy = d.width_mm / 2;
  return {Eigen::Vector2d(-hx, -hy) + d.corner_offsets_mm[0],
          Eigen::Vector2d(hx, -hy) + d.corner_offsets_mm[1],
          Eigen::Vector2d(hx, hy) + d.corner_offsets_mm[2],
          Eigen::Vector2d(-hx, hy) + d.corner_offsets_mm[3]};
}

/// The face as an analysis stores it, placed by `design_to_scan`; `flip_x` turns its plan
/// frame half a turn (as a scan whose X runs against the design x names it).
inline FaceAnalysis makeFace(const DesignFace& d, FaceSide side,
                             const Eigen::Isometry3d& design_to_scan, bool flip_x = false) {
  FaceAnalysis f;
  f.side = side;
  const Eigen::Matrix3d r = design_to_scan.linear();
  f.plane.normal = r * designNormal(d);
  f.plane.point_mm = design_to_scan.translation();
  f.frame.origin_mm = design_to_scan.translation();
  f.frame.z_axis = r * Eigen::Vector3d::UnitZ();
  f.frame.x_axis = (flip_x ? -1.0 : 1.0) * (r * Eigen::Vector3d::UnitX());
  f.frame.y_axis = f.frame.z_axis.cross(f.frame.x_axis);
  std::vector<Eigen::Vector2d> plan;
  std::vector<double> heights;
  const Eigen::Vector3d n = designNormal(d);
  for (double x = -d.length_mm / 2 + d.spacing_mm / 2; x < d.length_mm / 2; x += d.spacing_mm) {
    for (double y = -d.width_mm / 2 + d.spacing_mm / 2; y < d.width_mm / 2; y += d.spacing_mm) {
      const Eigen::Vector2d p(x, y);
      if (!isSteel(d, p)) continue;
      const Eigen::Vector3d scan = design_to_scan * (onPlane(d, p) + d.height(p) * n);
      plan.push_back(f.frame.toPlan(scan));
      heights.push_back(f.plane.signedDistance(scan));
    }
  }
  f.face_points = plan.size();
  f.height_grid = buildHeightGrid(plan, heights, d.cell_mm);
  const std::size_t stride = std::max<std::size_t>(1, plan.size() / 20000);
  for (std::size_t i = 0; i < plan.size(); i += stride)
    f.sample_mm.push_back(plan[i].cast<float>());
  for (const auto& c : designCorners(d)) {
    const Eigen::Vector3d scan = design_to_scan * onPlane(d, c);
    const Eigen::Vector2d pl = f.frame.toPlan(scan);
    const int index = pl.y() < 0 ? (pl.x() < 0 ? 0 : 1) : (pl.x() < 0 ? 3 : 2);
    f.corners[static_cast<std::size_t>(index)].position_mm = scan;
    f.corners[static_cast<std::size_t>(index)].plan_mm = pl;
  }
  const auto at = [&](int i) { return f.corners[static_cast<std::size_t>(i)].position_mm; };
  f.length_mm = 0.5 * ((at(1) - at(0)).norm() + (at(2) - at(3)).norm());
  f.width_mm = 0.5 * ((at(3) - at(0)).norm() + (at(2) - at(1)).norm());
  f.corner_method = "fixture";
  f.contour_method = "fixture";
  return f;
}

/// Design frame to scan frame: yaw about z, then a tilt about x, then a shift.
inline Eigen::Isometry3d placement(double yaw_deg, double tilt_deg,
                                   const Eigen::Vector3d& shift_mm) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.rotate(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  m.rotate(Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()));
  m.pretranslate(shift_mm);
  return m;
}

/// Brute-force reference: residuals of the 2-D least-squares fit of `next` onto `base`, the
/// turn found by an exhaustive search over [-steps, steps] × step_rad.
inline std::array<Eigen::Vector2d, 4> leastSquaresResiduals(
    const std::array<Eigen::Vector2d, 4>& next, const std::array<Eigen::Vector2d, 4>& base,
    int steps = 20000, double step_rad = 1e-7) {
  double best = std::numeric_limits<double>::infinity();
  std::array<Eigen::Vector2d, 4> out{};
  for (int k = -steps; k <= steps; ++k) {
    const Eigen::Matrix2d r = Eigen::Rotation2Dd(step_rad * k).toRotationMatrix();
    Eigen::Vector2d t = Eigen::Vector2d::Zero();
    for (std::size_t j = 0; j < 4; ++j) t += 0.25 * (base[j] - r * next[j]);
    double s = 0.0;
    std::array<Eigen::Vector2d, 4> res{};
    for (std::size_t j = 0; j < 4; ++j) {
      res[j] = r * next[j] + t - base[j];
      s += res[j].squaredNorm();
    }
    if (s < best) {
      best = s;
      out = res;
    }
  }
  return out;
}

}  // namespace towerscan::engine::fixture
