#pragma once
/// Voxel downsampling with 64-bit voxel keys (a 30 m scan at a 1 mm leaf has ~2.7e13
/// voxels, where PCL's 32-bit index overflows), and its curvature-adaptive variant.

#include "engine/core/Cloud.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace towerscan::engine {

struct VoxelParams {
  /// Edge of a cubic voxel, mm.
  double leaf_mm = 10.0;
  /// Keep each input point's voxel in VoxelResult::point_voxel (4 bytes a point), so that
  /// a stage run on the downsampled cloud can map back to the full cloud.
  bool record_point_voxel = true;
  /// Voxels holding fewer points are dropped (1 keeps all). In a dense scan a stray
  /// outlier keeps a voxel to itself; 2 drops those before anything else sees them.
  int min_points = 1;
  /// Voxels holding fewer than this share of a typical voxel's points (the count of the
  /// voxel holding the median point; the 20th-percentile point when a third of the points sit
  /// in under 1 % of the voxels, as on a dense end face) are dropped too, 0 keeps all. At a
  /// coarse leaf a dense scan's uniform outliers fill many voxels with a few points each,
  /// while a surface voxel holds hundreds: a count relative to the typical one drops the
  /// former only.
  double min_typical_share = 0.0;
  /// Threads for the parallel loops.
  int threads = 1;
};

/// VoxelResult::point_voxel of a point whose voxel was dropped (min_points).
inline constexpr std::uint32_t kNoVoxel = 0xFFFFFFFFu;

struct VoxelResult {
  /// One point per occupied voxel: the centroid of its input points, same origin as the
  /// input. Voxels are in key order, so the output is the same for any thread count.
  Cloud cloud;
  /// Input points per voxel, parallel to cloud.points.
  std::vector<std::uint32_t> counts;
  /// The voxel (index into cloud.points) of every input point, kNoVoxel if its voxel was
  /// dropped; empty unless recorded.
  std::vector<std::uint32_t> point_voxel;
  std::size_t input_points = 0;
  /// Points in voxels dropped for holding fewer than min_points.
  std::size_t dropped_points = 0;
  /// cloud.size() / input_points.
  double kept_fraction = 0.0;
  /// Adaptive variant only: coarse voxels that were refined to the fine leaf.
  std::size_t refined_voxels = 0;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Centroid per voxel of `leaf_mm`, the grid anchored at the cloud's minimum corner.
/// Keys are hashed per thread and the voxels numbered in key order; each centroid sums its
/// points in input order, so the result is the same for any thread count. Memory beyond
/// the cloud: 4 bytes a point and about 100 bytes a voxel. Throws Error("preprocess.voxel") on an
/// empty cloud, a non-positive leaf, non-finite coordinates, a grid beyond 2^62 voxels, or when no
/// voxel holds min_points.
[[nodiscard]] VoxelResult voxelDownsample(const Cloud& cloud, const VoxelParams& params);

struct AdaptiveVoxelParams {
  /// Leaf on flat plate, mm.
  double coarse_leaf_mm = 20.0;
  /// Leaf where the surface bends (plate edges, ribs, corners), mm.
  double fine_leaf_mm = 5.0;
  /// Neighbouring coarse centroids (within 4 coarse leaves) over which the local PCA is
  /// taken.
  int k_neighbours = 16;
  /// Surface variation λ0/(λ0+λ1+λ2) above which a coarse voxel is refined: a plane gives
  /// ~0, a right-angled edge up to ~0.08, an isotropic blob 1/3.
  double curvature_threshold = 0.02;
  /// As VoxelParams::record_point_voxel.
  bool record_point_voxel = true;
  /// Threads for the parallel loops.
  int threads = 1;
};

/// Curvature-adaptive voxel filter: a coarse pass, then PCA surface variation over each
/// coarse centroid's k nearest centroids; the points of coarse voxels above the threshold
/// are regridded at the fine leaf. Output: the coarse centroids of flat voxels, then the
/// fine centroids. Throws Error("preprocess.voxel") as voxelDownsample does, and when
/// fine_leaf_mm > coarse_leaf_mm or k_neighbours < 3.
[[nodiscard]] VoxelResult adaptiveVoxelDownsample(const Cloud& cloud,
                                                  const AdaptiveVoxelParams& params);

struct LeafBudgetParams {
  /// The leaf is never finer than this, mm.
  double min_leaf_mm = 20.0;
  /// Surface voxels wanted at most.
  std::size_t max_voxels = 30000;
  /// Points of the even subsample the voxels are counted on.
  std::size_t sample_points = 100000;
  /// Voxels under this share of the typical voxel's points are not counted as surface (as
  /// VoxelParams::min_typical_share).
  double min_typical_share = 0.05;
};

struct LeafChoice {
  double leaf_mm = 0.0;
  /// Surface area the subsample covers, mm²: the largest, over the leaves min_leaf_mm × 2^k
  /// (k ≤ 5), of leaf² × its voxels holding two or more of its points and at least
  /// min_typical_share of the typical count (outliers fill the others).
  double surface_area_mm2 = 0.0;
};

/// The leaf at which the scan's surfaces fill about max_voxels voxels (area / leaf²), at
/// least min_leaf_mm; min_leaf_mm when the cloud has no more points than that. The leaf
/// follows the measured density and extent, so that a stage run on the voxels costs about
/// the same for 1M and 100M points. One sort of an even subsample's Morton codes gives the
/// area. Throws Error("preprocess.voxel") on an empty cloud or bad parameters.
[[nodiscard]] LeafChoice leafForVoxelBudget(const Cloud& cloud, const LeafBudgetParams& params);

/// The input points whose voxel is in `kept_voxels` (indices into result.cloud), in
/// ascending order: maps a selection made on the downsampled cloud back to the full one.
/// Throws Error("preprocess.voxel") when point_voxel was not recorded or a voxel index is
/// out of range.
[[nodiscard]] std::vector<std::uint32_t> expandToInput(const VoxelResult& result,
                                                       std::span<const std::uint32_t> kept_voxels,
                                                       int threads = 1);

/// The in-place form of selectPoints(cloud, expandToInput(result, kept_voxels)): keeps the
/// points of `cloud` (the input `result` was made from) whose voxel is in `kept_voxels`, in
/// their order, without a second cloud; the freed capacity's pages are released. Throws
/// Error("preprocess.voxel") as expandToInput does, and when the cloud's size is not
/// result.input_points.
void keepInputPoints(const VoxelResult& result, std::span<const std::uint32_t> kept_voxels,
                     Cloud& cloud);

}  // namespace towerscan::engine
