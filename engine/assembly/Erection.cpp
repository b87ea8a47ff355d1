// Virtual erection (issue 18). Each joint is one seated check (checkAssembly): its placement
// takes the upper segment's scan frame into the lower one's, so the poses chain by product
// from the bottom segment's lower face, which stands on a level foundation. Nothing is fitted
// across joints: the chain stacks each joint's errors exactly as erection would.
#include "engine/assembly/Erection.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "erection";

std::string label(const ErectionSegment& s) {
  return "'" + s.name + "' (order " + std::to_string(s.order) + ")";
}

/// Why segment `s` cannot take its part in a joint, needing its `side` face; empty if it can.
std::string unusable(const ErectionSegment& s, FaceSide side) {
  if (s.analysis == nullptr) {
    return "segment " + label(s) + " is missing" + (s.problem.empty() ? "" : ": " + s.problem);
  }
  const bool upper = side == FaceSide::Upper;
  if (!(upper ? s.analysis->upper : s.analysis->lower)) {
    return "segment " + label(s) + " has no " + (upper ? "upper" : "lower") + " end face";
  }
  return {};
}

TowerPoint pointAt(const Eigen::Vector3d& tower_mm, const Eigen::Vector3d& axis_tower,
                   const ErectionTolerances& tolerances) {
  TowerPoint p;
  p.height_mm = tower_mm.z();
  p.axis_offset_mm = tower_mm.head<2>();
  const Eigen::Vector3d a = axis_tower.normalized();
  p.lean_mrad = 1e3 * std::atan2(a.head<2>().norm(), a.z());
  p.lean_xy_mrad = 1e3 * a.head<2>() / a.z();
  p.limit_mm = tolerances.verticalityLimitMm(p.height_mm);
  p.vertical_pass = p.axis_offset_mm.norm() <= p.limit_mm;
  return p;
}

}  // namespace

Eigen::Vector3d cornerCentroid(const FaceAnalysis& face) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& corner : face.corners) c += 0.25 * corner.position_mm;
  return c;
}

Eigen::Isometry3d towerFrameOf(const FaceAnalysis& bottom_lower_face) {
  const SeatFrame seat = SeatFrame::of(bottom_lower_face);
  const Eigen::Vector3d z = seat.axes.col(2);
  const Eigen::Vector3d c = cornerCentroid(bottom_lower_face);
  const Eigen::Vector3d origin = c - z.dot(c - seat.origin_mm) * z;
  Eigen::Isometry3d to_tower = Eigen::Isometry3d::Identity();
  to_tower.linear() = seat.axes.transpose();
  to_tower.translation() = -(seat.axes.transpose() * origin);
  return to_tower;
}

void evaluateTower(const std::vector<ErectionSegment>& segments,
                   const std::vector<std::optional<Eigen::Isometry3d>>& poses,
                   const ErectionTolerances& tolerances, std::vector<ErectionJoint>& joints,
                   std::optional<ErectionTop>& top, bool& pass) {
  pass = true;
  for (ErectionJoint& j : joints) {
    j.at.reset();
    j.pass.reset();
    if (!j.broken.empty() || !poses[j.upper]) {
      pass = false;
      continue;
    }
    const ScanAnalysis& lower = *segments[j.lower].analysis;
    const ScanAnalysis& upper = *segments[j.upper].analysis;
    j.at = pointAt(*poses[j.lower] * cornerCentroid(*lower.upper),
                   poses[j.upper]->linear() * upper.axis, tolerances);
    if (j.step_pass && j.contact_pass)
      j.pass = j.at->vertical_pass && *j.step_pass && *j.contact_pass;
    pass = pass && j.pass.value_or(false);
  }
  top.reset();
  const std::size_t last = segments.size() - 1;
  if (poses[last] && segments[last].analysis->upper) {
    const ScanAnalysis& s = *segments[last].analysis;
    top = ErectionTop{pointAt(*poses[last] * cornerCentroid(*s.upper),
                              poses[last]->linear() * s.axis, tolerances)};
  }
  pass = pass && top && top->point.vertical_pass;
}

ErectionResult erectTower(const std::vector<ErectionSegment>& segments,
                          const ErectionParams& params) {
  const Stopwatch watch;
  const ErectionTolerances& tol = params.tolerances;
  if (segments.size() < 2) throw Error(kStage, "a tower needs at least two segments");
  if (!(tol.verticality_ratio > 0.0) || (tol.verticality_mm && !(*tol.verticality_mm >= 0.0)) ||
      !(tol.corner_step_mm >= 0.0) || !(tol.min_contact_ratio >= 0.0) ||
      !(tol.min_contact_ratio <= 1.0)) {
    throw Error(kStage,
                "tolerances need verticality_ratio > 0, verticality_mm >= 0, corner_step_mm >= 0 "
                "and min_contact_ratio in [0, 1]");
  }
  for (std::size_t i = 1; i < segments.size(); ++i) {
    if (segments[i].order <= segments[i - 1].order) {
      throw Error(kStage, "segments must be given bottom first in increasing order: " +
                              label(segments[i]) + " follows " + label(segments[i - 1]));
    }
  }
  AssemblyParams assembly = params.assembly;
  assembly.mode = PlacementMode::Seated;

  ErectionResult out;
  out.tolerances = tol;
  out.poses.assign(segments.size(), std::nullopt);
  if (const std::string why = unusable(segments[0], FaceSide::Lower); why.empty()) {
    out.poses[0] = towerFrameOf(*segments[0].analysis->lower);
  } else {
    out.warnings.push_back("erection: the tower frame is the bottom segment's lower face, and " +
                           why + "; no segment has a place in the tower");
  }
  for (std::size_t i = 0; i + 1 < segments.size(); ++i) {
    ErectionJoint j;
    j.lower = i;
    j.upper = i + 1;
    const ErectionSegment& lo = segments[i];
    const ErectionSegment& up = segments[i + 1];
    if (up.order != lo.order + 1) {
      j.broken = "segments of order " + std::to_string(lo.order + 1) + " to " +
                 std::to_string(up.order - 1) + " are missing";
    } else if (std::string why = unusable(lo, FaceSide::Upper); !why.empty()) {
      j.broken = std::move(why);
    } else if (why = unusable(up, FaceSide::Lower); !why.empty()) {
      j.broken = std::move(why);
    }
    if (j.broken.empty()) {
      AssemblyContext context;
      context.upper_design_x = lo.design_x;
      context.lower_design_x = up.design_x;
      context.next_height_mm = segmentHeightMm(*up.analysis);
      try {
        const AssemblyReport r =
            checkAssembly(*lo.analysis->upper, *up.analysis->lower, assembly, context);
        j.transform = Eigen::Isometry3d(r.placement.transform);
        j.joint_lean_mrad = r.placement.lean_mrad;
        j.twist_deg = r.placement.twist_deg;
        j.rest = r.joint.rest;
        for (std::size_t c = 0; c < 4; ++c) {
          j.corner_steps_mm[c] = r.pairs[c].in_plane_mm;
          j.max_corner_step_mm = std::max(j.max_corner_step_mm, r.pairs[c].in_plane_mm);
        }
        j.step_pass = j.max_corner_step_mm <= tol.corner_step_mm;
        if (r.joint.cells_with_verdict > 0) {
          j.contact_ratio = r.joint.contact_ratio;
          j.contact_pass = *j.contact_ratio >= tol.min_contact_ratio;
        }
        j.warnings = r.warnings;
      } catch (const Error& e) {
        j.broken = "seating " + label(up) + " on " + label(lo) + " failed: " + e.what();
      }
    }
    if (j.broken.empty() && out.poses[i]) {
      out.poses[i + 1] = *out.poses[i] * j.transform;
    } else if (!j.broken.empty()) {
      out.warnings.push_back("erection: the chain breaks between " + label(lo) + " and " +
                             label(up) + ": " + j.broken +
                             "; nothing above it has a place in the tower");
    }
    out.joints.push_back(std::move(j));
  }
  evaluateTower(segments, out.poses, tol, out.joints, out.top, out.pass);
  if (out.poses.back() && !out.top) {
    out.warnings.push_back("erection: the top segment " + label(segments.back()) +
                           " has no upper face; the tower's top is unknown");
  }
  out.elapsed_ms = watch.elapsedMs();
  return out;
}

}  // namespace towerscan::engine
