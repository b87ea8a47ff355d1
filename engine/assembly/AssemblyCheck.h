#pragma once
/// The virtual assembly of segment N+1 on segment N: N+1 placed on N (seated, or as the files
/// lie), corner-by-corner errors of N's upper face against N+1's lower face, the best-fit
/// rigid alignment of the two, and the geometry of the joint.

#include "engine/assembly/JointGeometry.h"
#include "engine/assembly/Seating.h"
#include "engine/core/Geometry.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

struct AssemblyParams {
  /// A pair passes when every corner error is at most this, mm.
  double tolerance_mm = 10.0;
  /// Refuse faces whose length or width differ by more than this factor.
  double max_size_ratio = 1.2;
  /// Seated (the default: the scans may be in any frames) or site (one common frame).
  PlacementMode mode = PlacementMode::Seated;
  /// The crew's in-plane rule (seated mode).
  SeatingRule rule = SeatingRule::LeastSquaresCorners;
  /// Contact threshold of the gap map and cell counts (JointParams).
  JointParams joint;
  /// The correspondence of the corners (seated mode).
  OrientationParams orientation;
  /// N+1's height used for lean_mm_at_top when its scan has no upper face, mm.
  double nominal_next_height_mm = 6000.0;
};

/// What the check knows besides the two faces.
struct AssemblyContext {
  /// The design x direction of segment N (N+1), in its own scan frame: the orientation hint.
  std::optional<Eigen::Vector3d> upper_design_x;
  std::optional<Eigen::Vector3d> lower_design_x;
  /// N+1's height along its axis (segmentHeightMm of its scan), mm.
  std::optional<double> next_height_mm;
};

struct CornerPair {
  CornerName corner = CornerName::BottomLeft;  ///< N's name
  /// N+1's own name of the corner set on it (renamed by the chosen turn).
  CornerName lower_corner = CornerName::BottomLeft;
  /// lower-face corner (placed) minus upper-face corner, N's scan frame, mm.
  Eigen::Vector3d delta_mm = Eigen::Vector3d::Zero();
  double error_mm = 0.0;  ///< |delta_mm|
  /// The step in N's face plane, along N's section sides (plan x, y projected on the plane).
  Eigen::Vector2d in_plane_xy_mm = Eigen::Vector2d::Zero();
  double in_plane_mm = 0.0;  ///< |in_plane_xy_mm|
  /// Along N's face normal: N+1's corner above N's, mm.
  double gap_mm = 0.0;
};

/// What is left after the best rigid motion of N+1's outline onto N's: separates a
/// misplaced segment (large errors, small residuals) from a misfabricated one.
struct BestFit {
  std::array<double, 4> residuals_mm{};  ///< per corner, indexed by CornerName
  double rotation_deg = 0.0;
  /// Shift of the corners' centroid (N+1 onto N), N's scan frame.
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  double rms_mm = 0.0;
};

struct OrientationChoice {
  double chosen_deg = 0.0;  ///< N+1's plan frame turned about the axis against N's
  /// (best − second) / standard error of the outline match; infinite when noiseless,
  /// NaN in site mode (no choice made).
  double margin = 0.0;
  bool ambiguous = false;
  bool hint_used = false;
  std::vector<OrientationCandidate> candidates;
};

struct Placement {
  PlacementMode mode = PlacementMode::Seated;
  SeatingRule rule = SeatingRule::LeastSquaresCorners;
  /// p_N = transform · p_N+1: N+1's scan frame to N's scan frame.
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  double rotation_deg = 0.0;                                 ///< angle of the transform's rotation
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();  ///< the transform's translation
  /// N+1's axis after placement against N's axis, mrad; its offset at N+1's top, mm.
  double lean_mrad = 0.0;
  double lean_mm_at_top = 0.0;
  double lean_height_mm = 0.0;        ///< the height used for lean_mm_at_top
  bool lean_height_measured = false;  ///< from N+1's scan, else nominal_next_height_mm
  /// Turn from N's long sides to N+1's after placement, about N's face normal, degrees.
  double twist_deg = 0.0;
  OrientationChoice orientation;
};

struct AssemblyReport {
  std::array<CornerPair, 4> pairs{};  ///< indexed by N's CornerName
  double max_error_mm = 0.0;
  double min_error_mm = 0.0;
  double tolerance_mm = 0.0;
  bool within_tolerance = false;
  BestFit best_fit;
  Placement placement;
  JointGeometry joint;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// N+1 placed on N by `params.mode`, then everything measured in N's scan frame. Throws
/// Error("assembly", …) when the two faces cannot be the same section or N+1 cannot rest
/// on N.
[[nodiscard]] AssemblyReport checkAssembly(const FaceAnalysis& upper_of_n,
                                           const FaceAnalysis& lower_of_next,
                                           const AssemblyParams& params,
                                           const AssemblyContext& context = {});

/// The segment's height along its axis from its two faces; nullopt without both.
[[nodiscard]] std::optional<double> segmentHeightMm(const ScanAnalysis& scan);

}  // namespace towerscan::engine
