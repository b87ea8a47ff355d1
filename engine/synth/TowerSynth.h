#pragma once
/// Synthetic towers (issue 18): segments stacked bottom to top, each scanned whole (both end
/// faces) in a frame of its own, each face with a drawn perpendicularity error and warp, and
/// the truth of the virtual erection from the exact geometry (docs/SYNTH.md, "Towers").

#include "engine/synth/SegmentSynth.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace towerscan::engine {

struct TowerSynthParams {
  std::size_t segments = 30;
  /// Each scan's section, points, noise, stations and scene. both_faces is forced on; the
  /// pair's fields (next_*_error_mm, face tilts and warps, twist, frames, lying) are not used.
  SynthParams scan;
  /// Each end face's perpendicularity error is drawn up to this, at any azimuth, mrad.
  double max_face_tilt_mrad = 0.15;
  /// The warp (SynthParams::upper_face_warp_mm) of a joint's lower face is drawn within
  /// ±this, mm; the face seated on it carries the opposite warp within ±warp_mismatch_mm.
  /// Unequal propeller warps rock N+1 on a ridge through the centre, which leaves the seated
  /// lean to the noise, so mating faces are drawn to mate.
  double max_face_warp_mm = 0.5;
  double warp_mismatch_mm = 0.02;
  /// Each section corner moved by up to this in plan (fabrication), mm: the corner steps.
  double corner_deviation_mm = 1.0;
  /// Each scan in a frame of its own: any yaw, a tilt up to 2°, offsets of 1–5 km.
  bool own_frames = true;
};

struct TowerFaceTruth {
  double tilt_mrad = 0.0;
  double tilt_azimuth_deg = 0.0;
  double warp_mm = 0.0;
  /// Its four section corners on its plane, scan frame, by the design corner order.
  std::array<Eigen::Vector3d, 4> corners_mm{};
  /// Its plane's normal up the segment axis, scan frame.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

/// One joint of the erected truth, in the tower frame (Erection.h): at the corner centroid
/// of the lower segment's upper face.
struct TowerJointTruth {
  double height_mm = 0.0;
  Eigen::Vector2d axis_offset_mm = Eigen::Vector2d::Zero();
  /// The upper segment's axis against the design vertical (angle, and x/y slopes), mrad.
  double lean_mrad = 0.0;
  Eigen::Vector2d lean_xy_mrad = Eigen::Vector2d::Zero();
  /// The upper segment's axis against the lower one's (SeatedTruth::lean_mrad).
  double joint_lean_mrad = 0.0;
};

struct TowerSynthTruth {
  /// Per segment, bottom first: its design frame to its scan frame, its design x in its scan
  /// frame, its scan frame to the tower frame, and its two faces.
  std::vector<Eigen::Isometry3d> design_to_scan;
  std::vector<Eigen::Vector3d> design_x;
  std::vector<Eigen::Isometry3d> scan_to_tower;
  std::vector<TowerFaceTruth> lower_faces;
  std::vector<TowerFaceTruth> upper_faces;
  std::vector<TowerJointTruth> joints;  ///< joints[i] seats segment i+1 on segment i
  /// The top segment's upper-face corner centroid and its axis.
  TowerJointTruth top;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Receives segment `index`'s scan (bottom first) as soon as it is generated.
using TowerScanSink = std::function<void(std::size_t index, SynthScan&& scan)>;

/// Generates the tower's scans (into `sink`) and its truth; deterministic for the params.
/// Throws Error("synth", …) for invalid parameters.
[[nodiscard]] TowerSynthTruth synthesizeTower(const TowerSynthParams& params,
                                              const TowerScanSink& sink);

}  // namespace towerscan::engine
