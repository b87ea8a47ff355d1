#pragma once
/// Corrections of a virtual erection (issue 18): for each joint that lets the tower leave its
/// verticality funnel or drift, the shims at the lower segment's upper-face corners (or the
/// re-machining of that face) that aim the segment above back at the design vertical, and
/// the tower predicted with every fix in place.
///
/// The rule, joint by joint from the bottom, each fix carried into the joints above: the
/// joint is corrected when the top of the segment it seats would lie outside the funnel, or
/// that segment would lean more than drift_lean_mrad. The fix turns that segment about the
/// joint's centre so that its top lands on the design vertical; the turn about the face
/// normal (twist) is not a shim's to give and is left alone. A joint's own corner steps and
/// contact are not changed by a tilt: those failures are reported, not corrected.

#include "engine/assembly/Erection.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

struct CorrectionParams {
  /// Shims and machining depths are given to this, mm.
  double shim_resolution_mm = 0.1;
  /// The thickest shim a joint may take, mm; a fix that needs more re-machines the face.
  double max_shim_mm = 6.0;
  /// A joint is corrected when the segment above it leans more than this, mrad; nullopt: the
  /// funnel's slope, 1000 / ErectionTolerances::verticality_ratio (0.25 mrad at 1/4000).
  std::optional<double> drift_lean_mrad;
};

struct JointCorrection {
  std::size_t joint = 0;  ///< index into ErectionResult::joints
  std::string reason;
  /// "shims" (every shim within max_shim_mm) or "re-machining".
  std::string method;
  /// At the lower segment's upper-face corners (indexed by its CornerName), mm: shim
  /// thickness, and the depth to machine off that face for the same tilt.
  std::array<double, 4> shims_mm{};
  std::array<double, 4> machining_mm{};
  bool shims_within_max = true;
  /// The slope the fix adds to the seat, along the lower face's seat x and y, mrad.
  Eigen::Vector2d tilt_mrad = Eigen::Vector2d::Zero();
  /// The segment above, after the fix: its lean, and its top's offset from the design vertical.
  double lean_after_mrad = 0.0;
  std::optional<Eigen::Vector2d> top_offset_after_mm;
};

struct CorrectionResult {
  std::vector<JointCorrection> corrections;
  /// The tower with every fix in place (as ErectionResult's fields).
  std::vector<ErectionJoint> joints;
  std::vector<std::optional<Eigen::Isometry3d>> poses;
  std::optional<ErectionTop> top;
  bool pass = false;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Corrections of `erection` (of `segments`). Throws Error("erection", …) for invalid params.
[[nodiscard]] CorrectionResult correctTower(const std::vector<ErectionSegment>& segments,
                                            const ErectionResult& erection,
                                            const CorrectionParams& params = {});

/// The motion, in the lower segment's scan frame, that raising `base_upper_face` by
/// `raise_mm` at its corners (shims; negative: machined off) gives the segment seated on it:
/// it then rests on the plane through the raised corners.
[[nodiscard]] Eigen::Isometry3d raisedSeatMotion(const FaceAnalysis& base_upper_face,
                                                 const std::array<double, 4>& raise_mm);

}  // namespace towerscan::engine
