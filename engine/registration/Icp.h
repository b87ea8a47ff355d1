#pragma once
/// Refinement of multi-station registration: all stations at once by a joint point-to-plane
/// ICP over every overlapping pair, with validated correspondences (alpha-shape paper,
/// Sec. 2.1) and robust weights.

#include "engine/core/Cloud.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace towerscan::engine {

struct IcpParams {
  /// Voxel leaf each station is downsampled to before ICP, mm; the correction found on
  /// the samples is then applied to every point.
  double leaf_mm = 20.0;
  /// Neighbours of a sample whose plane gives its normal.
  int normal_neighbours = 12;
  /// Each station's position in the scan frame as given (before correction), mm: normals
  /// are turned toward it and matches need like-facing normals, so the far side of a plate
  /// is rejected outright, and the point-to-plane bound can stay wide until the stations
  /// settle. Empty: unknown, normals are unoriented, the test sign-blind and the bound
  /// follows the residuals from the first iteration.
  std::vector<Eigen::Vector3d> viewpoints_mm;
  /// Correspondence distance of the first iteration, mm; must exceed the expected
  /// registration error (20 mm and 0.2° move a point 10 m away by up to ~55 mm). The
  /// point-to-point bound shrinks from here by 0.7 per iteration; the point-to-plane bound
  /// (also the cut-off of the Tukey weights) by 0.5 whenever no station moved more than 2 %
  /// of it, down to the larger of plane_distance_mm and 4.4 median residuals.
  double max_distance_mm = 100.0;
  /// Final bound on the point-to-point distance of a correspondence, mm: at least the
  /// sample spacing (about leaf_mm on dense scans). Raised to twice the samples' median
  /// spacing on sparse scans.
  double min_distance_mm = 40.0;
  /// Smallest bound on the point-to-plane distance, mm: rejects matches on a parallel
  /// surface nearby (a rib) that a point-to-point bound at the sample spacing lets through.
  double plane_distance_mm = 5.0;
  /// Largest angle between the normals of a correspondence, degrees.
  double max_normal_angle_deg = 20.0;
  /// Joint iterations (again for the others when a station is refused by the bounds).
  int max_iterations = 40;
  /// An iteration moving the samples less than this (at their centroid) and turning less
  /// than converged_deg ends ICP once the distances are at their minimum, mm.
  double converged_mm = 0.005;
  double converged_deg = 0.0005;
  /// A total correction beyond either bound is refused: the given transform is kept.
  double max_correction_mm = 100.0;
  double max_correction_deg = 0.5;
  /// A direction of the joint motion constrained less than this share of the
  /// best-constrained one is left as given (an eigenvalue of the normal equations): truly
  /// unconstrained slides stay put. Two pairs of stations that share mostly parallel planes
  /// and a few poles and boxes slide against each other at ~5e-5, which must be solved.
  double min_constraint = 1e-6;
  /// The same without viewpoints, where matches on the far side of a plate cannot be
  /// rejected and would drive the weak slides: they are left as given.
  double min_constraint_unoriented = 0.002;
  /// Fewer accepted correspondences than this, or a lower fitness, counts as diverged.
  std::size_t min_correspondences = 200;
  double min_fitness = 0.02;
  /// The station that stays fixed and defines the frame.
  std::size_t anchor = 0;
  /// Threads for normals, correspondence search and the normal equations.
  int threads = 1;
};

/// ICP figures of one station.
struct IcpStation {
  std::size_t station = 0;
  std::size_t samples = 0;  ///< downsampled points ICP ran on
  /// Share of the samples with an accepted correspondence in the last iteration.
  double fitness = 0.0;
  /// RMS point-to-plane distance of the accepted correspondences, mm.
  double rmse_mm = 0.0;
  std::size_t correspondences = 0;
  /// The correction (scan frame) and its size: the shift of the station's centroid, mm,
  /// and the rotation angle, degrees. Identity when refused.
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
  double correction_mm = 0.0;
  double correction_deg = 0.0;
  int iterations = 0;
  bool converged = false;
  /// False when the given transform was kept (the anchor, divergence, a refused bound).
  bool applied = false;
  bool anchor = false;
  std::vector<std::string> warnings;
};

struct IcpResult {
  /// One entry per station index of the cloud.
  std::vector<IcpStation> stations;
  /// Per station, the correction to apply (identity where refused): applyStationCorrections.
  std::vector<Eigen::Isometry3d> corrections;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Registers every station of `cloud` (Cloud::station) but the anchor against all the
/// others, jointly: one least-squares step over all stations' motions per iteration. A station
/// whose ICP diverges, does not converge, or whose correction exceeds a bound, keeps its given
/// transform with a warning (and the others are solved again without it). Deterministic for any
/// thread count. Throws Error("registration", ...) for an empty cloud or an invalid parameter; a
/// cloud without station indices is one station, a warning.
[[nodiscard]] IcpResult registerStations(const Cloud& cloud, const IcpParams& params);

}  // namespace towerscan::engine
