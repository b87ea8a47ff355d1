// Assembly check, after Sec. 3.2.2, eq. (19), of the alpha-shape paper: corner-by-corner
// Euclidean errors between segment N's upper face and segment N+1's lower face. Eq. (19)
// as printed subtracts squared coordinates; the intent, the Euclidean norm of the
// difference, is used here, in 3-D. The paper compares scans already in one frame; here
// N+1 is first seated on N (Seating.h, issue 13), since the two are scanned apart, each in a
// frame of its own ("site" mode keeps the files' common frame). Added (neither paper does
// it): the residuals after the best rigid motion of N+1's corners onto N's (Umeyama without
// scale), so a misplaced segment (large errors, small residuals) is told from a
// misfabricated one. Everything is computed in N's seat coordinates, about N's face centroid,
// and only the reported vectors are turned into N's scan frame.
#include "engine/assembly/AssemblyCheck.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

namespace towerscan::engine {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

void checkSize(const char* what, double upper_mm, double lower_mm, double max_ratio) {
  if (!(upper_mm > 0.0) || !(lower_mm > 0.0)) {
    throw Error("assembly", std::string("a face has no ") + what);
  }
  const double ratio = std::max(upper_mm, lower_mm) / std::min(upper_mm, lower_mm);
  if (ratio > max_ratio) {
    throw Error("assembly", std::string("the faces cannot be the same section: ") + what + " " +
                                std::to_string(upper_mm) + " mm against " +
                                std::to_string(lower_mm) + " mm (ratio " + std::to_string(ratio) +
                                " > " + std::to_string(max_ratio) + ")");
  }
}

Eigen::Isometry3d scanToSeat(const SeatFrame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = f.axes.transpose();
  t.translation() = -(f.axes.transpose() * f.origin_mm);
  return t;
}

Eigen::Isometry3d seatToScan(const SeatFrame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = f.axes;
  t.translation() = f.origin_mm;
  return t;
}

OrientationFace orientationFace(const FaceAnalysis& face, const SeatFrame& seat,
                                const std::optional<Eigen::Vector3d>& design_x,
                                std::vector<std::string>& warnings, const char* which) {
  OrientationFace out;
  for (const CornerName name : kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    out.corners_mm[c] = seat.toSeat(face.corners[c].position_mm).head<2>();
  }
  out.outline_mm.reserve(face.sample_mm.size());
  for (const auto& p : face.sample_mm)
    out.outline_mm.push_back(seat.planToSeat(face, p.cast<double>()));
  if (out.outline_mm.empty()) {
    for (const HeightCell& cell : face.height_grid.cells)
      out.outline_mm.push_back(seat.planToSeat(face, cell.centroid_mm));
  }
  if (design_x) {
    const Eigen::Vector2d d = (seat.axes.transpose() * *design_x).head<2>();
    if (d.norm() > 0.1 * design_x->norm() && design_x->norm() > 0.0) {
      out.design_x = d.normalized();
    } else {
      warnings.push_back(std::string("assembly: the ") + which +
                         " scan's design x hint is not in its face plane (nor zero); ignored");
    }
  }
  return out;
}

// Where N+1's plane rests on the smoothed field, plane on plane: on its highest usable cell
// known to a third of the contact gap (a measured one at d − k·u, as restOnField sets it).
double flatRestHeight(const SmoothedField& field, const JointParams& params) {
  double top = -std::numeric_limits<double>::infinity();
  double any = top;
  for (const CombinedCell& c : field.cells) {
    if (!c.enough_points) continue;
    const double lifted = c.d_mm - (c.modelled ? 0.0 : params.support_sigmas) * c.uncertainty_mm;
    any = std::max(any, lifted);
    if (c.uncertainty_mm <= params.contact_gap_mm / 3.0) top = std::max(top, lifted);
  }
  return std::isfinite(top) ? top : any;
}

double signedAngle(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(from.x() * to.y() - from.y() * to.x(), from.dot(to));
}

}  // namespace

std::optional<double> segmentHeightMm(const ScanAnalysis& scan) {
  if (!scan.upper || !scan.lower) return std::nullopt;
  return (scan.upper->frame.origin_mm - scan.lower->frame.origin_mm).dot(scan.axis);
}

AssemblyReport checkAssembly(const FaceAnalysis& upper_of_n, const FaceAnalysis& lower_of_next,
                             const AssemblyParams& params, const AssemblyContext& context) {
  const Stopwatch watch;
  if (!(params.tolerance_mm >= 0.0) || !(params.max_size_ratio >= 1.0)) {
    throw Error("assembly", "tolerance_mm must be >= 0 and max_size_ratio >= 1");
  }
  if (!(params.joint.contact_gap_mm > 0.0))
    throw Error("assembly", "contact_gap_mm must be positive");
  checkSize("length", upper_of_n.length_mm, lower_of_next.length_mm, params.max_size_ratio);
  checkSize("width", upper_of_n.width_mm, lower_of_next.width_mm, params.max_size_ratio);

  AssemblyReport report;
  report.tolerance_mm = params.tolerance_mm;
  const SeatFrame base_seat = SeatFrame::of(upper_of_n);
  const SeatFrame next_seat = SeatFrame::of(lower_of_next);
  std::array<Eigen::Vector3d, 4> base;
  std::array<Eigen::Vector3d, 4> next;
  for (std::size_t c = 0; c < 4; ++c) {
    base[c] = base_seat.toSeat(upper_of_n.corners[c].position_mm);
    next[c] = next_seat.toSeat(lower_of_next.corners[c].position_mm);
  }

  // next_to_base: N+1's seat coordinates to N's.
  Eigen::Isometry3d next_to_base = scanToSeat(base_seat) * seatToScan(next_seat);
  Placement& placement = report.placement;
  placement.mode = params.mode;
  placement.rule = params.rule;
  double turn_deg = 0.0;
  RestKind rest_kind = RestKind::None;
  double rest_depth_sigmas = 0.0;
  if (params.mode == PlacementMode::Site) {
    placement.orientation.margin = std::numeric_limits<double>::quiet_NaN();
    if (upper_of_n.frame.x_axis.dot(lower_of_next.frame.x_axis) < 0.0) {
      report.warnings.push_back(
          "assembly: the two faces' x axes point opposite ways; corner names may not correspond");
    }
  } else {
    const OrientationFace base_face =
        orientationFace(upper_of_n, base_seat, context.upper_design_x, report.warnings, "upper");
    const OrientationFace next_face =
        orientationFace(lower_of_next, next_seat, context.lower_design_x, report.warnings, "lower");
    OrientationResult orientation = chooseOrientation(base_face, next_face, params.orientation);
    for (auto& w : orientation.warnings) report.warnings.push_back("assembly: " + w);
    turn_deg = orientation.candidates[orientation.chosen].turn_deg;
    placement.orientation = {turn_deg, orientation.margin, orientation.ambiguous,
                             orientation.hint_used, std::move(orientation.candidates)};

    std::array<Eigen::Vector2d, 4> renamed;
    for (const CornerName name : kCornerNames)
      renamed[static_cast<std::size_t>(name)] =
          next_face.corners_mm[static_cast<std::size_t>(pairedCorner(name, turn_deg))];
    const Rigid2d in_plane = placeInPlane(renamed, base_face.corners_mm, params.rule);
    // Face on face: N+1's plane (seat z = 0) on N's, turned and shifted in it.
    next_to_base = Eigen::Isometry3d::Identity();
    next_to_base.linear().topLeftCorner<2, 2>() = in_plane.rotation();
    next_to_base.translation().head<2>() = in_plane.shift_mm;

    if (upper_of_n.height_grid.empty() || lower_of_next.height_grid.empty()) {
      report.warnings.push_back(
          "assembly: a face has no height grid (an analysis from before grids were kept): N+1 "
          "is set plane on plane, with no contact or gap map");
    } else {
      // N+1's weight acts through its section's centre: its placed corners' centroid.
      Eigen::Vector2d centre = Eigen::Vector2d::Zero();
      for (const auto& p : renamed) centre += 0.25 * in_plane.apply(p);
      const std::vector<CombinedCell> field = combinedField(upper_of_n, base_seat, lower_of_next,
                                                            next_seat, next_to_base, params.joint);
      // The tilt is decided on the cells as measured (JointParams::plane_rest_sigmas); plane on
      // plane, the model's highest point sets the height.
      FieldRest field_rest = restOnField(field, centre, params.joint);
      if (field_rest.kind == RestKind::PlaneOnPlane)
        field_rest.plane.offset_mm = flatRestHeight(smoothField(field, params.joint), params.joint);
      if (!field_rest.on_certain_cells) {
        report.warnings.push_back(
            "assembly: too few gap cells are known to a third of the contact gap around N+1's "
            "centre; N+1 rests on less certain cells, and its lift carries their noise");
      }
      rest_kind = field_rest.kind;
      rest_depth_sigmas = field_rest.depth_sigmas;
      const SupportFacet& facet = field_rest.plane;
      const Eigen::Vector3d normal =
          Eigen::Vector3d(-facet.slope.x(), -facet.slope.y(), 1.0).normalized();
      Eigen::Isometry3d rest = Eigen::Isometry3d::Identity();
      rest.linear() =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal).toRotationMatrix();
      const Eigen::Vector3d pivot(centre.x(), centre.y(), 0.0);
      rest.translation() =
          Eigen::Vector3d(centre.x(), centre.y(), facet.at(centre)) - rest.linear() * pivot;
      next_to_base = rest * next_to_base;
    }
  }

  // Corners after placement, in N's seat coordinates.
  Eigen::Matrix<double, 3, 4> upper;
  Eigen::Matrix<double, 3, 4> lower;
  for (const CornerName name : kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    const CornerName from = pairedCorner(name, turn_deg);
    const auto col = static_cast<Eigen::Index>(c);
    upper.col(col) = base[c];
    lower.col(col) = next_to_base * next[static_cast<std::size_t>(from)];
    CornerPair& pair = report.pairs[c];
    pair.corner = name;
    pair.lower_corner = from;
    const Eigen::Vector3d delta = lower.col(col) - upper.col(col);
    pair.delta_mm = base_seat.axes * delta;
    pair.error_mm = delta.norm();
    pair.in_plane_xy_mm = delta.head<2>();
    pair.in_plane_mm = delta.head<2>().norm();
    pair.gap_mm = delta.z();
  }
  const auto by_error = [](const CornerPair& a, const CornerPair& b) {
    return a.error_mm < b.error_mm;
  };
  report.max_error_mm =
      std::max_element(report.pairs.begin(), report.pairs.end(), by_error)->error_mm;
  report.min_error_mm =
      std::min_element(report.pairs.begin(), report.pairs.end(), by_error)->error_mm;
  report.within_tolerance = report.max_error_mm <= params.tolerance_mm;

  const Eigen::Matrix4d motion = Eigen::umeyama(lower, upper, false);
  const Eigen::Matrix3d rotation = motion.topLeftCorner<3, 3>();
  double sum2 = 0.0;
  for (Eigen::Index c = 0; c < 4; ++c) {
    const Eigen::Vector3d moved = rotation * lower.col(c) + motion.block<3, 1>(0, 3);
    const double r = (moved - upper.col(c)).norm();
    report.best_fit.residuals_mm[static_cast<std::size_t>(c)] = r;
    sum2 += r * r;
  }
  report.best_fit.rms_mm = std::sqrt(sum2 / 4.0);
  report.best_fit.rotation_deg = Eigen::AngleAxisd(rotation).angle() * kDeg;
  // The motion of the centroid: independent of where the frame's origin lies.
  report.best_fit.translation_mm =
      base_seat.axes * (upper.rowwise().mean() - lower.rowwise().mean());

  // The placement as a motion of N+1's scan frame into N's.
  const Eigen::Isometry3d whole = seatToScan(base_seat) * next_to_base * scanToSeat(next_seat);
  placement.transform = whole.matrix();
  placement.rotation_deg = Eigen::AngleAxisd(whole.linear()).angle() * kDeg;
  placement.translation_mm = whole.translation();
  const Eigen::Vector3d base_axis =
      base_seat.axes.transpose() * upper_of_n.frame.z_axis.normalized();
  const Eigen::Vector3d next_axis =
      next_to_base.linear() *
      (next_seat.axes.transpose() * lower_of_next.frame.z_axis.normalized());
  const double lean = std::atan2(base_axis.cross(next_axis).norm(), base_axis.dot(next_axis));
  placement.lean_mrad = lean * 1e3;
  if (context.next_height_mm && *context.next_height_mm > 0.0) {
    placement.lean_height_mm = *context.next_height_mm;
    placement.lean_height_measured = true;
  } else {
    placement.lean_height_mm = params.nominal_next_height_mm;
    report.warnings.push_back(
        "assembly: N+1's scan has no upper face; lean_mm_at_top uses the "
        "nominal height of " +
        std::to_string(static_cast<int>(std::lround(params.nominal_next_height_mm))) + " mm");
  }
  placement.lean_mm_at_top = placement.lean_height_mm * std::sin(lean);
  const auto long_sides = [](const Eigen::Matrix<double, 3, 4>& c) {
    return Eigen::Vector2d(((c.col(1) - c.col(0)) + (c.col(2) - c.col(3))).head<2>());
  };
  placement.twist_deg = signedAngle(long_sides(upper), long_sides(lower)) * kDeg;

  report.joint =
      jointGeometry(upper_of_n, base_seat, lower_of_next, next_seat, next_to_base, params.joint);
  report.joint.rest = rest_kind;
  report.joint.rest_depth_sigmas = rest_depth_sigmas;
  if (!report.joint.gap_map.empty() && report.joint.cells_without_verdict > 0) {
    report.warnings.push_back("assembly: " + std::to_string(report.joint.cells_without_verdict) +
                              " of " + std::to_string(report.joint.gap_map.size()) +
                              " gap cells have no contact verdict (too few points or an "
                              "uncertainty above a third of the contact gap)");
  }
  report.elapsed_ms = watch.elapsedMs();
  return report;
}

}  // namespace towerscan::engine
