#pragma once
/// Denoising by Euclidean clustering with the alpha-shape paper's density-seeded,
/// density-adaptive radii (Sec. 2.2, eqs. 2–4): keeps the segment, drops ground,
/// supports, clutter and stray outliers.

#include "engine/core/Cloud.h"
#include "engine/core/Geometry.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace towerscan::engine {

/// The ground plane is removed before clustering, because the supports join it to the
/// segment and plain Euclidean clustering would merge all three. The scan frame's +Z is
/// taken as up (terrestrial scanners level themselves; the segment itself may be tilted).
struct GroundParams {
  /// Off for scans already cropped to the segment.
  bool enabled = true;
  /// Points within this height of the ground plane, and all below it, are ground, mm.
  double band_mm = 25.0;
  /// RANSAC samples the points up to this height above the 1st-percentile Z, mm.
  double search_height_mm = 500.0;
  /// Largest angle between the ground normal and +Z, degrees.
  double max_tilt_deg = 10.0;
  /// RANSAC hypotheses.
  int iterations = 200;
  /// Least share of the low points the plane must hold.
  double min_inlier_fraction = 0.2;
  /// Ground is a filled plane: at least this share of the XY cells of its inliers'
  /// bounding box must hold an inlier. The lowest plane of a scan cropped to the segment
  /// is its lower face, a thin-walled ring covering far less, and is kept.
  double min_coverage = 0.4;
  /// Edge of those cells, mm (a twentieth of the plane's shorter side if that is less).
  double coverage_cell_mm = 200.0;
};

/// Supports (blocks, stools) stand between the ground and the segment and cluster with
/// it. In the kept clusters, the occupied XY cells are counted per height slice above the
/// ground; the segment begins at the lowest slice holding at least jump_ratio × the most
/// occupied slice below it (supports fill few cells, the segment's lowest slab many), and
/// points more than one slice below it are dropped as supports. No such jump: nothing is
/// cut. Needs the ground plane: without one nothing is cut.
struct SupportParams {
  /// Off to keep whatever the segment stands on.
  bool enabled = true;
  /// Height of a slice, mm.
  double slice_mm = 50.0;
  /// Edge of an XY occupancy cell, mm: coarse enough that a sparsely scanned wall still
  /// fills its cells.
  double cell_mm = 100.0;
  /// Occupancy, relative to the most occupied slice below, at which the segment begins.
  double jump_ratio = 2.0;
  /// Points a cell needs to count as occupied (stray outliers are gone by then).
  int min_cell_points = 1;
  /// The lower face rests on the supports, whose shadows break it into pieces too small to
  /// cluster with the segment: up to this above the cut, every point inside the convex XY
  /// outline of the kept points there is kept too, mm.
  double face_slab_mm = 200.0;
};

struct DenoiseParams {
  /// Neighbours of the kernel density ρ_i (eq. 2).
  int k_neighbours = 16;
  /// The segment is a body, not a sheet: its cluster is the largest one whose spread
  /// along its thinnest principal axis (1-sigma) reaches this, so that a hall wall or a
  /// leftover of ground with more points is not taken for it, mm. None reaching it: the
  /// largest cluster, with a warning.
  double min_body_spread_mm = 100.0;
  /// Base radius r = radius_factor·σ_p (eq. 3; the paper's 3).
  double radius_factor = 3.0;
  /// Besides the segment's cluster, a cluster is kept when it has at least this share of
  /// that cluster's points and its bounding box lies within that cluster's box grown by
  /// attach_gap_mm: parts of the segment split off by occlusion, not clutter.
  double min_cluster_fraction = 0.001;
  /// See min_cluster_fraction, mm.
  double attach_gap_mm = 50.0;
  /// A sparsely scanned segment falls apart where supports shadow its corners and where
  /// walls are seen at grazing angles: clusters of min_cluster_fraction that come within
  /// link_gap_factor·σ_p of the segment's (directly or through other such clusters) are
  /// kept with it. About 230 mm at 300k points a scan, under the clearance of objects
  /// standing near a segment; 0 turns it off.
  double link_gap_factor = 10.0;
  GroundParams ground;
  SupportParams supports;
  /// Seed of the ground RANSAC.
  std::uint64_t seed = 1;
  /// Threads for the neighbour queries.
  int threads = 1;
};

struct DenoiseResult {
  /// Indices of the kept points into the input, ascending (selectPoints makes the cloud).
  std::vector<std::uint32_t> kept;
  std::size_t input_points = 0;
  /// Share of the input removed (the paper removed 46.3 %).
  double removed_fraction = 0.0;
  bool ground_found = false;
  Plane ground;                    ///< scan frame, normal up; meaningful when ground_found
  std::size_t ground_points = 0;   ///< removed as ground
  std::size_t support_points = 0;  ///< removed below the support cut
  /// Height of the support cut above the ground plane, mm (0 when nothing was cut).
  double support_cut_mm = 0.0;
  /// σ_p: the surfaces' median nearest-neighbour distance (outliers left out), mm.
  double sigma_p_mm = 0.0;
  double rho_max = 0.0;
  double min_radius_mm = 0.0;  ///< smallest r_i (densest point)
  double max_radius_mm = 0.0;  ///< largest r_i
  std::size_t cluster_count = 0;
  /// Sizes of the largest clusters (at most 32), descending.
  std::vector<std::size_t> cluster_sizes;
  std::size_t kept_clusters = 0;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Ground plane, then density-seeded Euclidean clustering keeping the segment's cluster
/// (see min_body_spread_mm) and its fragments, then the support cut. Clustering:
/// ρ_i = Σ_{j≤k} exp(−d_ij²/2σ_p²), r_i = 3σ_p(1 + 0.5(ρmax − ρ_i)/ρmax); seeds are taken
/// in decreasing ρ (ties by index, so the result is deterministic) and each cluster
/// grows from point j to every unlabelled point within j's own r_j. Meant for a voxel-
/// downsampled cloud; expandToInput (VoxelDownsample.h) maps the result back to the full
/// one. Throws Error("preprocess.denoise") on an empty cloud, invalid parameters, or
/// when fewer than k_neighbours + 1 points are left above the ground.
[[nodiscard]] DenoiseResult denoise(const Cloud& cloud, const DenoiseParams& params);

}  // namespace towerscan::engine
