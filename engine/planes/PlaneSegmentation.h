#pragma once
/// PCA-refined RANSAC plane segmentation (the gradient-contour paper, §2.1).

#include "engine/core/Cloud.h"
#include "engine/core/Geometry.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace towerscan::engine {

/// One plane and the cloud points assigned to it.
struct DetectedPlane {
  Plane plane;                         ///< scan frame; `plane.inliers == inliers.size()`
  std::vector<std::uint32_t> inliers;  ///< indices into the input cloud, ascending
};

struct PlaneSegmentationParams {
  /// d_th: a point within this distance of a plane supports it, mm.
  double distance_threshold_mm = 5.0;
  /// p: probability that some sample of T is all inliers (the paper's 0.99).
  double confidence = 0.99;
  /// N_minimum: planes with fewer points are removed, and extraction stops once fewer
  /// points than this remain unassigned.
  std::size_t min_points = 1000;
  /// A RANSAC candidate with fewer points ends the extraction (fragments smaller than
  /// min_points are kept until the merge/remove rules have seen them).
  std::size_t min_candidate_points = 50;
  /// Extraction stops after this many planes.
  std::size_t max_planes = 30;
  /// θ_th: planes closer than this in angle may merge, degrees (the paper's 15°).
  double merge_angle_deg = 15.0;
  /// Planes merge when at least this share of one's points lies within d_th of the other.
  double merge_fraction = 0.9;
  /// Candidates are scored on a random subset of this many unassigned points; the best
  /// one is then confirmed on all of them.
  std::size_t score_sample_points = 4096;
  /// Cap on T per plane.
  std::size_t max_iterations = 3000;
  /// Floor on the inlier ratio ω used in T, so that T stays bounded on clutter.
  double min_inlier_ratio = 0.02;
  std::uint64_t seed = 1;
  /// Threads for the full-cloud inlier passes.
  int threads = 1;
};

struct PlaneSegmentationResult {
  /// Largest first.
  std::vector<DetectedPlane> planes;
  std::size_t unassigned = 0;  ///< points in no plane
  std::size_t iterations = 0;  ///< RANSAC hypotheses drawn, over all planes
  std::size_t merged = 0;      ///< merges done by the optimisation rules
  std::size_t removed = 0;     ///< planes removed as too small
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// T = log(1 − p) / log(1 − ω^t): hypotheses needed so that, with probability p, one
/// sample of t points is all inliers when a share ω of the points are inliers
/// (the alpha-shape paper's eq. 6). At least 1; saturates for ω → 0.
[[nodiscard]] std::size_t ransacIterations(double confidence, double inlier_ratio,
                                           int sample_size = 3);

/// PCA plane of the given points (eqs. 6–8): centroid and the covariance's
/// smallest-eigenvalue eigenvector; rms_mm over those points. Needs at least 3 points,
/// else throws Error("planes").
[[nodiscard]] Plane fitPlanePca(const Cloud& cloud, const std::vector<std::uint32_t>& indices);

/// Extracts planes one after another by RANSAC (T adapted to the best inlier ratio so
/// far), refits each by PCA, then merges and removes planes by the paper's rules until
/// nothing changes. Deterministic for a given seed, whatever the thread count. Throws
/// Error("planes") on an empty cloud or invalid parameters. Thread-safe.
[[nodiscard]] PlaneSegmentationResult segmentPlanes(const Cloud& cloud,
                                                    const PlaneSegmentationParams& params);

/// The optimisation rules alone, on planes found elsewhere: refit each by PCA, merge two
/// planes whose normals are closer than merge_angle_deg when merge_fraction of one's
/// points lie within distance_threshold_mm of the other, remove planes with fewer than
/// min_points; repeat until stable. Adds to `result.merged` / `result.removed` /
/// `result.unassigned`.
void optimizePlanes(const Cloud& cloud, const PlaneSegmentationParams& params,
                    PlaneSegmentationResult& result);

}  // namespace towerscan::engine
