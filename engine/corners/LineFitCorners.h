#pragma once
/// The default corner method: robust lines along the four outer sides, intersected.

#include "engine/corners/CornerTypes.h"

namespace towerscan::engine {

struct LineFitParams {
  /// Side-wall points are taken this far from the face plane and no nearer, mm
  /// (the plate next to the face is flat; further down it bulges).
  double band_near_mm = 20.0;
  /// …and no further than this, mm.
  double band_far_mm = 300.0;
  /// Points within this of a side's first estimate are candidates for that side, mm.
  double side_tolerance_mm = 25.0;
  /// On the first pass, side-wall points are searched this far either side of the
  /// boundary-based side (a sparse or rasterised boundary can be well off the edge), mm.
  double outward_search_mm = 150.0;
  /// Points within this of a corner along a side are left out, so chamfers and
  /// rounding do not pull the side, mm (capped at a fifth of the side's length).
  double corner_margin_mm = 400.0;
  /// A side needs at least this share of its length (between the margins) covered.
  double min_coverage = 0.5;
  /// Wall points a side needs before its wall plane is used.
  std::size_t min_wall_points = 30;
  /// Floor on the 1-sigma offset of a boundary line: the outer boundary points lie up
  /// to a point spacing inside the true edge, so the floor is at least half the
  /// boundary's spacing along the side, mm.
  double boundary_floor_mm = 1.0;
  /// A side whose boundary and wall lines differ by more than this gets a warning: a
  /// sparse face's boundary lies about half its spacing inside the wall, mm.
  double max_boundary_gap_mm = 20.0;
  /// A side whose boundary and band near the face miss or cover less than min_coverage
  /// (its wall hidden there, its boundary thin: chamfers and partial visibility) takes its
  /// wall alone from up to this far, mm.
  double fallback_band_far_mm = 5000.0;
  /// …searched this far outward of its first estimate (a partly seen face's first
  /// rectangle can be short by most of the hidden part), mm.
  double fallback_search_mm = 1500.0;
  /// Added 1-sigma offset of such a side: its wall is extrapolated to the face, mm.
  double fallback_sigma_mm = 1.0;
  /// Side-wall candidates are read evenly from the wall points (or the cloud) up to this
  /// many, so a dense scan's walls cost no more than a fit needs (a side near the face then
  /// still holds thousands), mm-precise lines being set by the noise, not the count.
  std::size_t max_wall_points = 1'000'000;
  /// Iteratively reweighted least-squares rounds (Tukey biweight).
  int irls_iterations = 8;
  /// With the face's points given (CornerInput::face_points_mm), a side's boundary line is
  /// the outer edge of the points' band: those within this of the edge, which the plate ring
  /// must be thicker than, lie evenly across it, so their mean is half of it inside, mm.
  double ring_depth_mm = 20.0;
};

/// Fits each outer side as a line in the plan frame from the outer boundary points and,
/// when `cloud` is given, the outer side wall's points in the band near the face (a
/// robust plane, intersected with the face plane); adjacent sides intersect at the
/// corners. A side with too little boundary and wall near the face takes its line
/// from its wall further off (with a warning and a larger uncertainty). Uncertainty per
/// corner comes from the line-fit covariances. Throws
/// Error("corners", "face does not have four sides …") when a side cannot be found.
/// Thread-safe (pure function).
[[nodiscard]] CornerResult lineFitCorners(const CornerInput& input, const LineFitParams& params);

}  // namespace towerscan::engine
