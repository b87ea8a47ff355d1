#pragma once
/// Virtual erection of a whole tower (issue 18): every analysed segment stacked in order, each
/// seated on the one below by the seating rule (checkAssembly in seated mode: its lower face
/// on the upper face of the one below), the poses chained into one tower frame.
///
/// The tower frame: the bottom segment's lower face as it stands on a level foundation.
/// Origin at the corner centroid of that face (on its plane), z its plane normal pointing up
/// the tower (the design vertical is the z axis), x that face's plan x (the section's long
/// side) in the plane, y = z × x. Every axis offset below is (x, y) in this frame, mm.

#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

/// What each joint and the whole tower are held to.
struct ErectionTolerances {
  /// Verticality as H/n: the axis may be at most (height so far) / n off the design vertical.
  double verticality_ratio = 4000.0;
  /// When set, a fixed verticality bound instead of H/n, mm.
  std::optional<double> verticality_mm;
  /// Largest in-plane step between mating corners, mm.
  double corner_step_mm = 3.0;
  /// Smallest share of the joint's gap cells (with a verdict) in contact.
  double min_contact_ratio = 0.5;

  /// The verticality bound at `height_mm` above the tower frame's origin, mm.
  [[nodiscard]] double verticalityLimitMm(double height_mm) const {
    return verticality_mm ? *verticality_mm : std::abs(height_mm) / verticality_ratio;
  }
};

struct ErectionParams {
  /// How each joint is seated (mode is always Seated; tolerance_mm is not used here).
  AssemblyParams assembly;
  ErectionTolerances tolerances;
};

/// One segment of the tower in erection order.
struct ErectionSegment {
  std::string name;  ///< the scan's label (file or stored name)
  long order = 0;    ///< place in the tower, bottom first; a jump in it is a missing segment
  /// Its stored analysis; null when it is missing or its analysis failed (then `problem`).
  const ScanAnalysis* analysis = nullptr;
  std::string problem;
  /// Its design x direction in its own scan frame: decides the corner correspondence of a
  /// symmetric section (AssemblyContext).
  std::optional<Eigen::Vector3d> design_x;
};

/// A place on the tower's axis, tower frame.
struct TowerPoint {
  double height_mm = 0.0;
  Eigen::Vector2d axis_offset_mm = Eigen::Vector2d::Zero();  ///< from the design vertical
  /// The segment above's axis against the design vertical: its angle and its components
  /// (x, y slopes), mrad.
  double lean_mrad = 0.0;
  Eigen::Vector2d lean_xy_mrad = Eigen::Vector2d::Zero();
  double limit_mm = 0.0;  ///< the verticality bound at this height
  bool vertical_pass = false;
};

struct ErectionJoint {
  std::size_t lower = 0;  ///< indices into the input segments
  std::size_t upper = 0;
  /// Why this joint could not be seated; empty when it was.
  std::string broken;
  // The joint on its own (when seated):
  double joint_lean_mrad = 0.0;  ///< the upper segment's axis against the lower one's
  double twist_deg = 0.0;
  std::array<double, 4> corner_steps_mm{};  ///< in-plane, indexed by the lower face's CornerName
  double max_corner_step_mm = 0.0;
  std::optional<double> contact_ratio;  ///< none without height grids
  RestKind rest = RestKind::None;       ///< how the seating rested the upper segment
  /// Upper segment's scan frame to the lower one's (AssemblyReport::placement.transform).
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  // In the tower frame: only while every joint below is seated; the joint's axis point is
  // the corner centroid of the lower segment's upper face.
  std::optional<TowerPoint> at;
  /// Verdicts: nullopt where the figure is unknown.
  std::optional<bool> step_pass;
  std::optional<bool> contact_pass;
  std::optional<bool> pass;
  std::vector<std::string> warnings;
};

/// The tower above its last segment, or nullopt when the chain is broken or the top segment
/// has no upper face.
struct ErectionTop {
  TowerPoint point;  ///< the top segment's upper-face corner centroid and axis
};

struct ErectionResult {
  std::vector<ErectionJoint> joints;  ///< joints[i] seats segment i+1 on segment i
  /// Scan frame to tower frame of each segment; nullopt above a break.
  std::vector<std::optional<Eigen::Isometry3d>> poses;
  std::optional<ErectionTop> top;
  ErectionTolerances tolerances;
  /// Every joint and the top pass, and the chain is whole.
  bool pass = false;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Stacks `segments` (bottom first) joint by joint. Throws Error("erection", …) for fewer
/// than two segments, segments out of order, or invalid tolerances; a missing segment or a
/// joint that cannot be seated breaks the chain there (no tower-frame values above it).
[[nodiscard]] ErectionResult erectTower(const std::vector<ErectionSegment>& segments,
                                        const ErectionParams& params = {});

/// The tower frame of a bottom segment's lower face: tower coordinates of its scan frame.
[[nodiscard]] Eigen::Isometry3d towerFrameOf(const FaceAnalysis& bottom_lower_face);

/// Corner centroid of a face, scan frame.
[[nodiscard]] Eigen::Vector3d cornerCentroid(const FaceAnalysis& face);

/// The tower-frame figures of `joints` and the top under the segment poses `poses` (one per
/// segment, nullopt above a break): fills each joint's `at` and verdicts, `top` and `pass`.
/// erectTower uses it, and the corrections to predict the tower after their fixes.
void evaluateTower(const std::vector<ErectionSegment>& segments,
                   const std::vector<std::optional<Eigen::Isometry3d>>& poses,
                   const ErectionTolerances& tolerances, std::vector<ErectionJoint>& joints,
                   std::optional<ErectionTop>& top, bool& pass);

}  // namespace towerscan::engine
