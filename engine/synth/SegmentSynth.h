#pragma once
/// Synthetic laser scans of a stacked pair of steel tower segments, with exact ground
/// truth for the end faces that a virtual pre-assembly compares (issue 2 §4, docs/SYNTH.md).

#include "engine/core/Cloud.h"
#include "engine/core/Geometry.h"
#include "engine/io/PtxWriter.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

/// A scan's own frame (issue 13): p_scan = offset_mm + Rz(yaw) · Rz(az) · Rx(tilt) · Rz(−az) ·
/// p_world, az = tilt_azimuth_deg, i.e. a tilt about the design (or lying world) axis at
/// azimuth az from x, then a turn about the vertical and a shift.
struct SynthFrame {
  double yaw_deg = 0.0;
  double tilt_deg = 0.0;
  double tilt_azimuth_deg = 0.0;
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
};

struct SynthParams {
  /// Points per scan, approximately, everything included (segment, ground, clutter, outliers).
  std::size_t points = 1'000'000;
  /// Seed of every random choice; the same parameters give the same scans and truth.
  std::uint64_t seed = 1;

  /// Section length along the design x axis (the longer side), mm.
  double length_mm = 12600.0;
  /// Section width along the design y axis, mm.
  double width_mm = 8400.0;
  /// Segment height along its axis, mm.
  double height_mm = 6000.0;
  /// Thickness of the outer plates, mm.
  double plate_mm = 60.0;
  /// Cells of the multi-cell box; cells - 1 chamber walls run across the width.
  int cells = 3;
  /// Thickness of the inner chamber walls, mm.
  double chamber_wall_mm = 40.0;
  /// The chamber walls moved this far along design +x from their even spacing, mm. 0 keeps
  /// the section symmetric under a half turn (only hints can tell its ends apart); any other
  /// value gives the correspondence a feature to find (issue 13).
  double chamber_wall_offset_mm = 0.0;
  /// Stiffener ribs on the inside of the outer plates: depth, thickness and spacing, mm.
  double rib_depth_mm = 200.0;
  double rib_thickness_mm = 24.0;
  double rib_spacing_mm = 700.0;
  /// Leg of the 45° chamfer cut off each outer corner, mm; 0 for square corners.
  double chamfer_mm = 0.0;

  /// Design frame to scan frame: p_scan = offset_mm + Rz(yaw_deg) · Rx(tilt_deg) · p_design.
  double yaw_deg = 0.0;
  double tilt_deg = 0.0;
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();

  /// Range noise, 1-sigma, mm (Gaussian along each point's line of sight).
  double noise_mm = 1.0;
  /// Share of the points that are uniform outliers in the box around the scene.
  double outlier_fraction = 0.06;

  /// Registration error between stations, mm: each station's points are moved by a rigid
  /// motion about it (a shift of up to this, a turn moving a point 10 m away as much again).
  /// The truth stays the sampled geometry; the paper's multi-station registration was ~2.45 mm.
  double registration_mm = 0.0;

  /// Scanner stations per scan, spread around the segment.
  int stations = 4;
  /// Scan each segment whole: `stations` elevated and `stations` low stations per scan, so
  /// both end faces are in both scans. Otherwise N's scan has only elevated stations (its
  /// upper face) and N+1's only low ones (its lower face).
  bool both_faces = false;
  /// Horizontal distance of the stations from the outer walls, mm.
  double station_standoff_mm = 4500.0;
  /// Height of the elevated stations of segment N's scan above its upper face, mm.
  double station_rise_mm = 3000.0;
  /// Height of the low stations of segment N+1's scan above the ground, mm (below its lower face).
  double low_station_height_mm = 350.0;

  /// Density multiplier on N+1's lower end face: the paper's handheld scan of the ground
  /// interface, which the low stations see only at grazing angles. 1 = stations only.
  double handheld_factor = 8.0;

  /// Height of the four corner supports each segment stands on, mm (at most 1000).
  double support_height_mm = 800.0;
  /// Plan size of a support, mm (square).
  double support_size_mm = 800.0;
  /// Ground plane reaches this far beyond the section, mm; the hall wall stands at its edge.
  double ground_margin_mm = 6500.0;
  /// Boxes, poles and people-sized objects standing around each segment.
  int clutter_objects = 6;

  /// Largest fabrication deviation of segment N's section and upper face, mm.
  double upper_deviation_mm = 3.0;
  /// Corner errors of N+1's lower face against N's upper face are drawn within this
  /// range, mm. A maximum of 0 places N+1 exactly at its design position.
  double next_min_error_mm = 5.0;
  double next_max_error_mm = 60.0;

  /// Dense end faces (issue 14): this share of each scan's points is put on the end faces its
  /// stations look at, uniformly over the visible steel (1-2 mm spacing needs 3-12M points a
  /// scan at 0.3). 0: the station model's density (about 0.5 % on the face).
  double face_share = 0.0;
  /// Share of those face points that are mixed pixels: beams straddling the rim of the steel
  /// (within kRimBandMm), whose range is a random blend between the face and whatever the
  /// beam meets behind the rim. Needs face_share > 0.
  double mixed_pixel_share = 0.0;

  /// Each scan in a frame of its own (issue 13): when set, that scan's frame replaces
  /// yaw_deg, tilt_deg and offset_mm (which then apply to neither scan).
  std::optional<SynthFrame> upper_frame;
  std::optional<SynthFrame> lower_frame;
  /// The segment lies on its side: turned +90° about the design x axis (its axis horizontal,
  /// along −Y of its world) and resting on its bottom side wall on four supports of
  /// support_height_mm on a horizontal ground; the stations stand in front of its end faces.
  bool upper_lying = false;
  bool lower_lying = false;

  /// Fabrication errors (issue 13). Perpendicularity error of N's upper face and of N+1's
  /// lower face against their segment's axis: the face's up-pointing normal turns by this
  /// towards the design direction at the azimuth (0 = +x), on top of the drawn deviations.
  double upper_face_tilt_mrad = 0.0;
  double upper_face_tilt_azimuth_deg = 0.0;
  double lower_face_tilt_mrad = 0.0;
  double lower_face_tilt_azimuth_deg = 0.0;
  /// Warp of N's upper and N+1's lower face: a propeller-like out-of-plane deviation
  /// w = A · (2x / length) · (2y / width) in the segment's design plan, positive out of the
  /// segment, so the corners (±x, ±y) sit ±A off the end plane; the mean over the section is 0.
  double upper_face_warp_mm = 0.0;
  double lower_face_warp_mm = 0.0;
  /// Twist of the joint: N+1 is turned by this about the design z axis (the lower face
  /// against the upper face) on top of its drawn placement.
  double twist_deg = 0.0;

  /// The seated truth's gap map: cell size and the gap up to which a cell is in contact, mm.
  double gap_cell_mm = 100.0;
  double contact_gap_mm = 0.5;

  /// Keep SynthScan::labels (one byte per point).
  bool labels = false;
  /// Threads of the generation loops; the output does not depend on it.
  int threads = 1;
};

/// What a synthetic point was sampled from.
enum class SynthSurface : std::uint8_t {
  OuterWall,  ///< outer side of the outer plates, chamfers included
  EndFace,    ///< the steel of an end face: plate ring, chamber walls, rib ends
  InnerWall,  ///< inside the cells, seen through the open end
  Support,
  Ground,
  HallWall,
  Clutter,
  Outlier,
  MixedPixel,  ///< a beam straddling the rim of an end face (SynthParams::mixed_pixel_share)
};
inline constexpr std::size_t kSynthSurfaceCount = 9;

/// One scanner station, levelled in the design frame, looking at the segment.
struct SynthStation {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  ///< scan frame
  /// Station axes in the scan frame (columns): p_scan = position_mm + rotation · p_station.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  std::size_t points = 0;
  /// Above the upper face, otherwise low, below the lower face; for a lying segment: in
  /// front of the upper face, otherwise in front of the lower face.
  bool elevated = false;
};

/// The exact geometry of one end face as sampled, in the scan frame.
struct FaceTruth {
  FaceSide side = FaceSide::Upper;
  /// The end plane; its normal points out of the segment (up for an upper face).
  Plane plane;
  /// Plan frame: origin at the corners' centroid, z the face normal turned up, x along
  /// the longer side with x · X_scan > 0 (see docs/SYNTH.md), y = z × x.
  FaceFrame frame;
  /// Intersections of the outer side planes with the end plane, indexed by CornerName;
  /// with chamfers these lie outside the steel.
  std::array<Eigen::Vector3d, 4> corners_mm{};
  std::array<Eigen::Vector2d, 4> corners_plan_mm{};
  /// The outer outline (chamfer vertices included), counter-clockwise about frame z.
  std::vector<Eigen::Vector3d> outline_mm;
  Ring outline_plan;
  /// Mean corner-to-corner lengths of the two long sides and of the two short sides, mm.
  double length_mm = 0.0;
  double width_mm = 0.0;
  /// The segment's axis (unit, scan frame), pointing up the segment (from lower to upper face).
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  /// Perpendicularity error: the angle between frame z (the end plane's normal) and the axis,
  /// mrad, and the height it makes across the outline along the tilt direction, mm.
  double perpendicularity_mrad = 0.0;
  double perpendicularity_mm = 0.0;
  /// Warp amplitude A (SynthParams::upper_face_warp_mm / lower_face_warp_mm); plane and
  /// corners above are those of the end plane without it.
  double warp_mm = 0.0;
  /// Steel area of the end face (plate ring, chamber walls, rib ends), mm².
  double steel_area_mm2 = 0.0;
};

/// One synthetic scan: the cloud (scan frame, one station index per point) and its truth.
struct SynthScan {
  Cloud cloud;
  /// Per point, when SynthParams::labels; empty otherwise.
  std::vector<SynthSurface> labels;
  std::vector<SynthStation> stations;
  /// The face a check compares: the upper face of N, or the lower face of N+1.
  FaceTruth face;
  /// Points per SynthSurface.
  std::array<std::size_t, kSynthSurfaceCount> points_by_surface{};
  /// p_scan = design_to_scan · p_design (the lying turn included).
  Eigen::Isometry3d design_to_scan = Eigen::Isometry3d::Identity();
  bool lying = false;
};

/// Lower-face corner minus upper-face corner.
struct CornerErrorTruth {
  CornerName corner = CornerName::BottomLeft;
  Eigen::Vector3d delta_mm = Eigen::Vector3d::Zero();       ///< scan frame
  Eigen::Vector3d delta_plan_mm = Eigen::Vector3d::Zero();  ///< along N's upper-face frame x, y, z
  double error_mm = 0.0;                                    ///< |delta_mm|
};

/// One corner after seating: N+1's corner (moved by SeatedTruth::lower_to_upper) minus N's.
struct SeatedCornerTruth {
  CornerName corner = CornerName::BottomLeft;             ///< N's name
  CornerName lower_corner = CornerName::BottomLeft;       ///< the same corner's name on N+1's face
  Eigen::Vector3d delta_mm = Eigen::Vector3d::Zero();     ///< N's scan frame
  Eigen::Vector2d in_plane_mm = Eigen::Vector2d::Zero();  ///< along N's face frame x, y
  double in_plane_error_mm = 0.0;                         ///< |in_plane_mm|
  double gap_mm = 0.0;                                    ///< along N's face frame z
  double error_mm = 0.0;                                  ///< |delta_mm|
};

/// One cell of the gap map, in N's face plan frame.
struct GapCellTruth {
  Eigen::Vector2d centre_plan_mm = Eigen::Vector2d::Zero();
  /// Mean gap between the faces over the steel both faces have in the cell, mm.
  double gap_mm = 0.0;
  double overlap_mm2 = 0.0;
};

/// N+1 set on N by the seating rule (docs/SYNTH.md, "Seated truth"), from the exact geometry.
struct SeatedTruth {
  /// N+1's scan frame to N's scan frame.
  Eigen::Isometry3d lower_to_upper = Eigen::Isometry3d::Identity();
  std::array<SeatedCornerTruth, 4> corners{};  ///< indexed by N's CornerName
  double max_in_plane_error_mm = 0.0;
  /// The in-plane fit: turn (deg) and shift (mm, N's face plan) after the faces' planes meet.
  double fit_turn_deg = 0.0;
  Eigen::Vector2d fit_shift_mm = Eigen::Vector2d::Zero();
  /// N+1's resting plane over N's face plane: height at the section centroid (mm) and slope.
  Eigen::Vector2d centroid_plan_mm = Eigen::Vector2d::Zero();
  double rest_height_mm = 0.0;
  Eigen::Vector2d rest_slope = Eigen::Vector2d::Zero();
  /// The centroid lies on an edge or vertex of the hull: the candidate facets are averaged.
  bool rocking = false;
  /// Plan distance from the centroid to the nearest edge of its facet, mm: how far the
  /// centre of mass may move before N+1 tips onto another facet (infinite on a flat field).
  double rest_margin_mm = 0.0;
  /// Angle of N+1's axis against N's, mrad; that angle over N+1's height, mm; its direction
  /// in N's face plan (unit; zero when there is no lean).
  double lean_mrad = 0.0;
  double lean_mm_at_top = 0.0;
  Eigen::Vector2d lean_direction_plan = Eigen::Vector2d::Zero();
  double cell_mm = 100.0;
  double contact_gap_mm = 0.5;
  std::vector<GapCellTruth> cells;
  /// Overlap-weighted share of the cells whose gap is at most contact_gap_mm, and the
  /// share by count; the smallest and largest cell gaps, mm.
  double contact_ratio = 0.0;
  double contact_ratio_cells = 0.0;
  double min_gap_mm = 0.0;
  double max_gap_mm = 0.0;
};

struct SynthPair {
  /// Segment N, the lower one of the stack: the scan whose UPPER face is checked
  /// (upper.ply, the first argument of `towerscan check`).
  SynthScan upper;
  /// Segment N+1, stacked on N: the scan whose LOWER face is checked (lower.ply, the second).
  SynthScan lower;
  std::array<CornerErrorTruth, 4> errors{};  ///< indexed by CornerName
  double max_error_mm = 0.0;
  double min_error_mm = 0.0;
  /// p_scan = design_to_scan · p_design; the design frame has N's nominal upper face at z = 0.
  /// N's scan's (the same as upper.design_to_scan).
  Eigen::Isometry3d design_to_scan = Eigen::Isometry3d::Identity();
  /// The scans are in frames of their own (own frames or a lying segment); `errors` are then
  /// the drawn stack's, expressed in N's scan frame.
  bool separate_frames = false;
  /// Turn of N+1's lower face against N's upper face in the drawn stack (2-D least-squares
  /// fit of the corners about the face normal), deg.
  double stack_twist_deg = 0.0;
  SeatedTruth seated;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// The hard case the accuracy targets name: corners chamfered 250 mm, the pair turned 12°,
/// tilted 0.4° and offset (2.5e6, 1.1e6, 3e4) mm from the origin. Other fields unchanged.
[[nodiscard]] SynthParams chamferedTurnedTiltedOffset(SynthParams params);

/// Dense end faces: face_share 0.3 and mixed_pixel_share 0.02 (about 30 % of the points on
/// the face, the held-out pairs of issue 14). Other fields unchanged.
[[nodiscard]] SynthParams denseFaces(SynthParams params);

/// Each scan in a frame of its own, drawn from `seed`: any yaw, a tilt of 0-2° in any
/// direction, offsets of 1-5 km in X and Y and up to 50 m in Z.
[[nodiscard]] SynthParams ownFrames(SynthParams params, std::uint64_t seed);

/// Generates both scans and their truth. O(points); deterministic for a seed and
/// independent of `threads`. Throws Error("synth", ...) for invalid parameters.
[[nodiscard]] SynthPair synthesizePair(const SynthParams& params);

/// The scan split by station, each cloud in its station's own frame, for writePtx.
[[nodiscard]] std::vector<PtxStation> ptxStations(const SynthScan& scan);

[[nodiscard]] constexpr const char* surfaceLabel(SynthSurface surface) {
  switch (surface) {
    case SynthSurface::OuterWall:
      return "outer_wall";
    case SynthSurface::EndFace:
      return "end_face";
    case SynthSurface::InnerWall:
      return "inner_wall";
    case SynthSurface::Support:
      return "support";
    case SynthSurface::Ground:
      return "ground";
    case SynthSurface::HallWall:
      return "hall_wall";
    case SynthSurface::Clutter:
      return "clutter";
    case SynthSurface::Outlier:
      return "outlier";
    case SynthSurface::MixedPixel:
      return "mixed_pixel";
  }
  return "?";
}

}  // namespace towerscan::engine
