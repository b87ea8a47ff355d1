// Corrections of a virtual erection (issue 18). A shim set under N+1 at N's upper-face
// corners makes N+1 rest on the plane through the shim tops; re-machining N's face to the
// same plane, lowered so that no depth is negative, gives the same tilt. The fix of a joint
// is the turn taking the segment's base-to-top vector onto the one that ends on the design
// vertical, as a rotation vector in N's seat frame whose in-plane part is the seat's slope;
// the prediction then applies the rounded shims exactly (raisedSeatMotion), so rounding and
// the small-angle step show in the figures after the fix.
#include "engine/assembly/ErectionCorrections.h"

#include "engine/assembly/HeightPlane.h"
#include "engine/core/Error.h"
#include "engine/core/Format.h"
#include "engine/core/Stopwatch.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace towerscan::engine {
namespace {

std::array<Eigen::Vector2d, 4> seatCorners(const FaceAnalysis& face, const SeatFrame& seat) {
  std::array<Eigen::Vector2d, 4> out;
  for (std::size_t c = 0; c < 4; ++c) out[c] = seat.toSeat(face.corners[c].position_mm).head<2>();
  return out;
}

double quantize(double v, double step) {
  return std::round(v / step) * step;
}

double leanMrad(const Eigen::Vector3d& a) {
  return 1e3 * std::atan2(a.head<2>().norm(), a.z());
}

}  // namespace

Eigen::Isometry3d raisedSeatMotion(const FaceAnalysis& base_upper_face,
                                   const std::array<double, 4>& raise_mm) {
  const SeatFrame seat = SeatFrame::of(base_upper_face);
  const auto corners = seatCorners(base_upper_face, seat);
  std::vector<Eigen::Vector3d> pts;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (std::size_t c = 0; c < 4; ++c) {
    pts.emplace_back(corners[c].x(), corners[c].y(), raise_mm[c]);
    centre += 0.25 * corners[c];
  }
  const Eigen::Vector3d plane = fitHeightPlane(pts);
  const Eigen::Vector3d normal = Eigen::Vector3d(-plane.x(), -plane.y(), 1.0).normalized();
  const Eigen::Vector3d pivot(centre.x(), centre.y(), 0.0);
  Eigen::Isometry3d in_seat = Eigen::Isometry3d::Identity();
  in_seat.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal).toRotationMatrix();
  in_seat.translation() = pivot +
                          Eigen::Vector3d(0.0, 0.0, plane.head<2>().dot(centre) + plane.z()) -
                          in_seat.linear() * pivot;
  Eigen::Isometry3d seat_to_scan = Eigen::Isometry3d::Identity();
  seat_to_scan.linear() = seat.axes;
  seat_to_scan.translation() = seat.origin_mm;
  return seat_to_scan * in_seat * seat_to_scan.inverse();
}

CorrectionResult correctTower(const std::vector<ErectionSegment>& segments,
                              const ErectionResult& erection, const CorrectionParams& params) {
  const Stopwatch watch;
  const ErectionTolerances& tol = erection.tolerances;
  if (!(params.shim_resolution_mm > 0.0) || !(params.max_shim_mm >= 0.0) ||
      (params.drift_lean_mrad && !(*params.drift_lean_mrad > 0.0))) {
    throw Error(
        "erection",
        "corrections need shim_resolution_mm > 0, max_shim_mm >= 0 and drift_lean_mrad > 0");
  }
  if (segments.size() != erection.poses.size()) {
    throw Error("erection", "the corrections need the segments the erection was run on");
  }
  const double drift = params.drift_lean_mrad.value_or(1000.0 / tol.verticality_ratio);
  CorrectionResult out;
  out.joints = erection.joints;
  out.poses.assign(segments.size(), std::nullopt);
  out.poses[0] = erection.poses[0];
  if (!erection.joints.empty() && erection.joints[0].at && !erection.joints[0].at->vertical_pass) {
    out.warnings.push_back("corrections: the bottom segment's own lean puts its top " +
                           twoDecimals(erection.joints[0].at->axis_offset_mm.norm()) +
                           " mm off the vertical (limit " +
                           twoDecimals(erection.joints[0].at->limit_mm) +
                           " mm); only shims at the foundation correct that");
  }
  for (const ErectionJoint& j : erection.joints) {
    if (!j.broken.empty() || !out.poses[j.lower]) {
      out.warnings.push_back("corrections: none above the break below segment '" +
                             segments[j.upper].name + "'");
      break;
    }
    const Eigen::Isometry3d& below = *out.poses[j.lower];
    const ScanAnalysis& lower = *segments[j.lower].analysis;
    const ScanAnalysis& upper = *segments[j.upper].analysis;
    const Eigen::Isometry3d as_seated = below * j.transform;
    const Eigen::Vector3d axis = as_seated.linear() * upper.axis;
    std::optional<Eigen::Vector3d> top;
    if (upper.upper) top = as_seated * cornerCentroid(*upper.upper);
    std::string reason;
    if (top && top->head<2>().norm() > tol.verticalityLimitMm(top->z())) {
      reason = "the top of '" + segments[j.upper].name + "' would be " +
               twoDecimals(top->head<2>().norm()) + " mm off the vertical at " +
               twoDecimals(top->z()) + " mm (limit " +
               twoDecimals(tol.verticalityLimitMm(top->z())) + " mm)";
    } else if (leanMrad(axis) > drift) {
      reason = "'" + segments[j.upper].name + "' would lean " + twoDecimals(leanMrad(axis)) +
               " mrad (drift limit " + twoDecimals(drift) + " mrad)";
    }
    if (reason.empty()) {
      out.poses[j.upper] = as_seated;
      continue;
    }
    // The turn that lands the top on the vertical (plumbs the axis without a top).
    const Eigen::Vector3d pivot = below * cornerCentroid(*lower.upper);
    Eigen::Vector3d from = axis;
    Eigen::Vector3d to = Eigen::Vector3d::UnitZ();
    if (top) {
      from = *top - pivot;
      const double reach2 = from.squaredNorm() - pivot.head<2>().squaredNorm();
      if (reach2 > 0.0) to = Eigen::Vector3d(-pivot.x(), -pivot.y(), std::sqrt(reach2));
    }
    const Eigen::AngleAxisd turn(Eigen::Quaterniond::FromTwoVectors(from, to));
    const SeatFrame seat = SeatFrame::of(*lower.upper);
    const Eigen::Vector3d w =
        seat.axes.transpose() * (below.linear().transpose() * (turn.angle() * turn.axis()));
    const Eigen::Vector2d slope(-w.y(), w.x());
    JointCorrection fix;
    fix.joint = static_cast<std::size_t>(&j - erection.joints.data());
    fix.reason = reason;
    const auto corners = seatCorners(*lower.upper, seat);
    std::array<double, 4> raw{};
    for (std::size_t c = 0; c < 4; ++c) raw[c] = slope.dot(corners[c]);
    const double low = *std::min_element(raw.begin(), raw.end());
    for (std::size_t c = 0; c < 4; ++c)
      fix.shims_mm[c] = quantize(raw[c] - low, params.shim_resolution_mm);
    const double high = *std::max_element(fix.shims_mm.begin(), fix.shims_mm.end());
    std::array<double, 4> raise{};
    for (std::size_t c = 0; c < 4; ++c) {
      fix.machining_mm[c] = quantize(high - fix.shims_mm[c], params.shim_resolution_mm);
      raise[c] = -fix.machining_mm[c];
    }
    fix.shims_within_max = high <= params.max_shim_mm + 1e-9;
    fix.method = fix.shims_within_max ? "shims" : "re-machining";
    const Eigen::Isometry3d motion =
        raisedSeatMotion(*lower.upper, fix.shims_within_max ? fix.shims_mm : raise);
    const Eigen::Isometry3d fixed = below * motion * j.transform;
    out.poses[j.upper] = fixed;
    fix.tilt_mrad = 1e3 * slope;
    fix.lean_after_mrad = leanMrad(fixed.linear() * upper.axis);
    if (upper.upper) fix.top_offset_after_mm = (fixed * cornerCentroid(*upper.upper)).head<2>();
    out.corrections.push_back(std::move(fix));
  }
  evaluateTower(segments, out.poses, tol, out.joints, out.top, out.pass);
  for (const ErectionJoint& j : out.joints) {
    const std::string name = "joint '" + segments[j.lower].name + "' / '" + segments[j.upper].name;
    if (j.step_pass && !*j.step_pass) {
      out.warnings.push_back("corrections: " + name + "': corner steps up to " +
                             twoDecimals(j.max_corner_step_mm) + " mm (limit " +
                             twoDecimals(tol.corner_step_mm) +
                             " mm) are a fit-up offset in the face plane; no shim corrects them");
    }
    if (j.contact_pass && !*j.contact_pass) {
      out.warnings.push_back("corrections: " + name + "': contact ratio " +
                             twoDecimals(*j.contact_ratio) + " below " +
                             twoDecimals(tol.min_contact_ratio) +
                             "; a tilt does not change it (re-machine the faces flat)");
    }
  }
  out.elapsed_ms = watch.elapsedMs();
  return out;
}

}  // namespace towerscan::engine
