#pragma once
/// The geometry of the joint once N+1 is placed on N: each face's flatness and
/// perpendicularity, the wedge between the faces, the gap map and the contact ratio.

#include "engine/assembly/Seating.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace towerscan::engine {

struct JointParams {
  /// A cell is in contact when its gap is at most this, mm; a cell whose gap is less
  /// certain than a third of it gets no verdict.
  double contact_gap_mm = 0.5;
  /// Cells with fewer points (in either face) count for neither the contact nor flatness.
  std::size_t min_cell_points = 3;
  /// Nor do cells holding fewer than this share of their face's median cell count: a rim
  /// sliver of steel. Range noise runs along the beam, so it moves a point in plan and in
  /// height together; across the cell's inner border the sliver gains the points moved
  /// toward the station and loses those moved away, a bias of about σ_v·σ_h / (steel width)
  /// that std/√n does not show (0.1–0.5 mm on slivers of a few mm, measured).
  double min_cell_share = 0.25;
  /// N+1 rests on the hull of d − k·u (u: a cell's 1-sigma uncertainty): the hull of the
  /// means alone rests on the largest noise peak of hundreds of cells (about 3u above the
  /// truth), lifting N+1 and turning it. Resting at the chosen cells' means instead put that
  /// noise back (measured: contact 0.88 against 0.98 on sparse faces); so the cells it rests
  /// on show gaps of about −k·u, within their uncertainty. Plane on plane, the height is the
  /// highest point of the field's model (smoothField), whose cells stand at their value: a
  /// smooth fit has no noise peaks of its own.
  double support_sigmas = 3.0;
  /// N+1 rests plane on plane (its lower face plane on N's upper face plane, at the height
  /// of the highest cell of d − k·u) unless the field shows a real non-planar gap: unless a
  /// support cell of the facet lies deeper than this many sigmas below that rest. Sigma: the
  /// two cells' std/√n and twice the field's scatter beyond it (FieldRest::cell_scatter_mm),
  /// combined. Decided on the cells as measured, not on the field's model: resting on the
  /// model's shape tilted tower joints that mate flat by up to 0.04 mrad (a smooth bias of the
  /// scan geometry the model cannot tell from shape). On noise the facet's cells lie
  /// within about 2 sigma of it, yet tilt N+1 by 5–54 µrad (three noisy cells over the section); a
  /// wedge or a bump puts them far below. Negative: always the facet.
  double plane_rest_sigmas = 3.0;
  /// The combined field is smoothed by a weighted least-squares polynomial in plan of at most
  /// this degree, the degree chosen by BIC (smoothField); 0: no model, every cell as measured.
  int field_model_max_degree = 4;
  /// A cell whose mean lies further than this many sigmas (its std/√n, the scatter and the
  /// model's own, combined) from the model keeps its measured value and uncertainty: a real
  /// local bump (weld spatter, a burr), not noise. A rim cell of a sparse tower face reached 6.
  double field_residual_sigmas = 6.0;
  /// When more than this share of the fitted cells lies off the model, the field is not
  /// smooth at the cells' scale (steps, pads): it stays as measured.
  double field_model_max_outlier_share = 0.25;
};

/// How N+1 came to rest on N (seated mode).
enum class RestKind {
  None,          ///< site mode, or a face without a height grid: plane on plane, no field
  PlaneOnPlane,  ///< the field cannot tell a tilt from its noise: the face planes mate
  Facet,         ///< on the support facet of d − k·u above N+1's centre
};

/// The smooth model of the combined field (smoothField).
struct FieldModel {
  int degree = 0;                     ///< of the polynomial in plan; 0: none, cells as measured
  double scatter_mm = 0.0;            ///< the cells' scatter beyond std/√n about it, 1-sigma
  std::size_t cells_fitted = 0;       ///< usable cells the model was fitted to
  std::size_t cells_as_measured = 0;  ///< of those, off the model: kept as measured
};

/// One face on its own, from its height grid and plane.
struct FaceQuality {
  /// Cells with at least cellPointFloor points.
  std::size_t cells = 0;
  /// RMS and 1st-to-99th-percentile span of the cell means about their least-squares plane.
  double flatness_rms_mm = 0.0;
  double flatness_peak_to_valley_mm = 0.0;
  /// Median and largest 1-sigma uncertainty of a cell mean (std/√n), mm.
  double median_cell_uncertainty_mm = 0.0;
  double max_cell_uncertainty_mm = 0.0;
  /// Angle of the face plane's normal from the segment's own axis, mrad, and the height
  /// that makes across the section in the direction of the tilt, mm.
  double perpendicularity_mrad = 0.0;
  double perpendicularity_mm = 0.0;
};

/// A cell of N's grid where both faces have steel, after placement.
struct GapCell {
  std::int32_t ix = 0;  ///< N's upper-face grid cell
  std::int32_t iy = 0;
  /// Where the gap is figured: the centroid of N's points in the cell, N's plan frame.
  Eigen::Vector2d plan_mm = Eigen::Vector2d::Zero();
  /// N+1's steel above N's steel along N's face normal, mm (negative: overlap, site mode).
  double gap_mm = 0.0;
  double uncertainty_mm = 0.0;  ///< 1-sigma, from both cells' means or from the field's model
  bool modelled = false;        ///< gap and uncertainty from the field's model (smoothField)
  bool has_verdict = false;     ///< uncertainty ≤ contact_gap_mm / 3, enough points in both
  bool in_contact = false;      ///< has_verdict and gap_mm ≤ contact_gap_mm
};

struct JointGeometry {
  FaceQuality upper;  ///< N's upper face
  FaceQuality lower;  ///< N+1's lower face
  /// Angle between the two face planes after placement, mrad.
  double wedge_mrad = 0.0;
  double contact_gap_mm = 0.0;
  std::vector<GapCell> gap_map;
  std::size_t cells_with_verdict = 0;
  std::size_t cells_without_verdict = 0;
  std::size_t cells_in_contact = 0;
  /// cells_in_contact / cells_with_verdict (0 when no cell has a verdict).
  double contact_ratio = 0.0;
  double min_gap_mm = 0.0;
  double max_gap_mm = 0.0;
  /// Which rest the seating used, and the facet's rocking margin it was decided on: the
  /// deepest facet support cell below the plane-on-plane rest, in sigmas (infinite for a
  /// noiseless field that is not flat; 0 without a rest).
  RestKind rest = RestKind::None;
  double rest_depth_sigmas = 0.0;
  /// The smooth model of the combined field the gaps (and the plane-on-plane height) come from.
  FieldModel field_model;
};

/// The combined height field d = h_N − h_N+1 at each cell of N's grid that N+1 covers under
/// `next_to_base` (N+1's seat coordinates to N's): where N+1's lower plane must lie to touch.
struct CombinedCell {
  std::size_t base_cell = 0;                          ///< index into N's grid cells
  Eigen::Vector2d seat_mm = Eigen::Vector2d::Zero();  ///< N's seat coordinates
  double d_mm = 0.0;
  double uncertainty_mm = 0.0;
  bool enough_points = false;
  bool modelled = false;  ///< d_mm and uncertainty_mm from the field's model (smoothField)
};
/// enough_points: both cells hold at least cellPointFloor of their face.
[[nodiscard]] std::vector<CombinedCell> combinedField(
    const FaceAnalysis& base, const SeatFrame& base_seat, const FaceAnalysis& next,
    const SeatFrame& next_seat, const Eigen::Isometry3d& next_to_base, const JointParams& params);

/// The combined field after smoothing: each usable cell on the model (value and uncertainty),
/// unless it lies off it by JointParams::field_residual_sigmas (then as measured).
struct SmoothedField {
  std::vector<CombinedCell> cells;
  FieldModel model;
};
/// Fits the model to the usable cells of `field` (weights 1/(u² + s²), the degree up to
/// JointParams::field_model_max_degree by BIC, cells off the model left out and refitted).
[[nodiscard]] SmoothedField smoothField(std::vector<CombinedCell> field, const JointParams& params);

/// N+1's lower plane over N's seat plane, z = plane.at(x, y), and how it was chosen.
struct FieldRest {
  RestKind kind = RestKind::PlaneOnPlane;
  SupportFacet plane;
  double depth_sigmas = 0.0;  ///< JointGeometry::rest_depth_sigmas
  /// The cells' scatter beyond their std/√n, about the field's plane, mm: part of the sigma.
  double cell_scatter_mm = 0.0;
  /// The rest stands on cells known to a third of the contact gap; false: on every usable
  /// cell, since the certain ones do not surround the centre.
  bool on_certain_cells = true;
};

/// Where N+1, whose weight acts through `centre` (N's seat coordinates), comes to rest on the
/// usable cells of `field` by JointParams::plane_rest_sigmas. Throws Error("assembly", …) when
/// fewer than three usable cells surround the centre.
[[nodiscard]] FieldRest restOnField(const std::vector<CombinedCell>& field,
                                    const Eigen::Vector2d& centre, const JointParams& params);

/// The fewest points a cell of `grid` needs to count: min_cell_points, or min_cell_share of
/// the median count of the cells holding min_cell_points, whichever is more.
[[nodiscard]] std::size_t cellPointFloor(const HeightGrid& grid, const JointParams& params);

[[nodiscard]] FaceQuality faceQuality(const FaceAnalysis& face, const JointParams& params);

/// The joint after placement `next_to_base` (N+1's seat coordinates to N's).
[[nodiscard]] JointGeometry jointGeometry(const FaceAnalysis& base, const SeatFrame& base_seat,
                                          const FaceAnalysis& next, const SeatFrame& next_seat,
                                          const Eigen::Isometry3d& next_to_base,
                                          const JointParams& params);

}  // namespace towerscan::engine
