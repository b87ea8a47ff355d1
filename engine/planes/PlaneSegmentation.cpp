// PCA-refined RANSAC plane segmentation.
//
// Lu, Gao, Pan & Tang, "A point cloud contour extraction method based on plane
// segmentation" (shared/papers/plane-segmentation-gradient-contours.txt), §2.1: RANSAC planes
// extracted one after another (eqs. 1–5), each refitted by PCA (centroid eq. 6,
// centred samples eq. 7, covariance eq. 8, normal = smallest eigenvector), then merged
// (angle < θ_th = 15° and > 90 % of points within d_th) or removed (fewer than
// N_minimum points) until stable. The iteration count is the alpha-shape paper's
// eq. 6, T = log(1 − p) / log(1 − ω³), with ω updated from the best candidate so far.
//
// Speed: candidates are scored on a random subset of the unassigned points, and only
// the winner is confirmed on all of them (one parallel pass), so a plane costs
// T × subset + a few full passes instead of T full passes.

#include "engine/planes/PlaneSegmentation.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/spatial/Parallel.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "planes";

// A plane in the cloud's local frame: n · p + d = 0.
struct LocalPlane {
  Eigen::Vector3f normal;
  float offset;
};

LocalPlane toLocal(const Cloud& cloud, const Plane& plane) {
  const Eigen::Vector3d local_point = plane.point_mm - cloud.origin_mm;
  return {plane.normal.cast<float>(), static_cast<float>(-plane.normal.dot(local_point))};
}

// Indices of `pool` whose points lie within `threshold` of `plane`, in pool order.
std::vector<std::uint32_t> inliersOf(const Cloud& cloud, const std::vector<std::uint32_t>& pool,
                                     const LocalPlane& plane, float threshold, int threads) {
  const auto n = static_cast<std::ptrdiff_t>(pool.size());
  std::vector<std::uint8_t> keep(pool.size());
#pragma omp parallel for num_threads(threadsFor(pool.size(), kParallelMinCheap, threads)) \
    schedule(static)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    const auto& p = cloud.points[pool[static_cast<std::size_t>(k)]];
    keep[static_cast<std::size_t>(k)] = std::abs(plane.normal.dot(p) + plane.offset) < threshold;
  }
  std::vector<std::uint32_t> out;
  for (std::size_t k = 0; k < pool.size(); ++k)
    if (keep[k]) out.push_back(pool[k]);
  return out;
}

// Share of `indices` (strided to at most ~5000 points) within `threshold` of `plane`.
double shareWithin(const Cloud& cloud, const std::vector<std::uint32_t>& indices,
                   const LocalPlane& plane, float threshold) {
  const std::size_t stride = std::max<std::size_t>(1, indices.size() / 5000);
  std::size_t total = 0, close = 0;
  for (std::size_t k = 0; k < indices.size(); k += stride) {
    ++total;
    if (std::abs(plane.normal.dot(cloud.points[indices[k]]) + plane.offset) < threshold) ++close;
  }
  return total == 0 ? 0.0 : static_cast<double>(close) / static_cast<double>(total);
}

// Scoring points as separate coordinate arrays, so that the count loop vectorises.
struct Subset {
  std::vector<float> x, y, z;
  void resize(std::size_t m) {
    x.resize(m);
    y.resize(m);
    z.resize(m);
  }
  void set(std::size_t k, const LocalPoint& p) {
    x[k] = p.x();
    y[k] = p.y();
    z[k] = p.z();
  }
  [[nodiscard]] Eigen::Vector3f at(std::size_t k) const { return {x[k], y[k], z[k]}; }
  [[nodiscard]] std::size_t count(const Eigen::Vector3f& n, float offset, float threshold,
                                  std::size_t from, std::size_t to) const {
    const float nx = n.x(), ny = n.y(), nz = n.z();
    std::size_t c = 0;
    for (std::size_t k = from; k < to; ++k)
      c += std::abs(nx * x[k] + ny * y[k] + nz * z[k] + offset) < threshold ? 1u : 0u;
    return c;
  }
};

DetectedPlane makePlane(const Cloud& cloud, std::vector<std::uint32_t> inliers) {
  std::sort(inliers.begin(), inliers.end());
  DetectedPlane out;
  out.plane = fitPlanePca(cloud, inliers);
  out.inliers = std::move(inliers);
  return out;
}

void validate(const PlaneSegmentationParams& p) {
  if (!(p.distance_threshold_mm > 0.0))
    throw Error(kStage, "distance_threshold_mm must be positive");
  if (!(p.confidence > 0.0 && p.confidence < 1.0))
    throw Error(kStage, "confidence must lie in (0, 1)");
  if (!(p.merge_fraction > 0.0 && p.merge_fraction <= 1.0))
    throw Error(kStage, "merge_fraction must lie in (0, 1]");
  if (!(p.min_inlier_ratio > 0.0 && p.min_inlier_ratio < 1.0))
    throw Error(kStage, "min_inlier_ratio must lie in (0, 1)");
  if (p.score_sample_points < 3 || p.max_iterations == 0 || p.threads < 1)
    throw Error(kStage, "score_sample_points ≥ 3, max_iterations ≥ 1 and threads ≥ 1 required");
}

}  // namespace

std::size_t ransacIterations(double confidence, double inlier_ratio, int sample_size) {
  const double all_inliers = std::pow(std::clamp(inlier_ratio, 0.0, 1.0), sample_size);
  if (all_inliers >= 1.0) return 1;
  if (all_inliers <= 0.0) return static_cast<std::size_t>(-1);
  const double t = std::log(1.0 - confidence) / std::log1p(-all_inliers);
  if (!(t < 1e18)) return static_cast<std::size_t>(-1);
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(t)));
}

Plane fitPlanePca(const Cloud& cloud, const std::vector<std::uint32_t>& indices) {
  if (indices.size() < 3) throw Error(kStage, "a plane needs at least 3 points");
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto i : indices) sum += cloud.points[i].cast<double>();
  const double n = static_cast<double>(indices.size());
  const Eigen::Vector3d centroid = sum / n;  // eq. 6
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto i : indices) {
    const Eigen::Vector3d d = cloud.points[i].cast<double>() - centroid;  // eq. 7
    scatter.noalias() += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter / (n - 1.0));  // eq. 8
  Plane plane;
  plane.normal = eig.eigenvectors().col(0).normalized();
  plane.point_mm = cloud.origin_mm + centroid;
  plane.rms_mm = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) * (n - 1.0) / n);
  plane.inliers = indices.size();
  return plane;
}

void optimizePlanes(const Cloud& cloud, const PlaneSegmentationParams& params,
                    PlaneSegmentationResult& result) {
  auto& planes = result.planes;
  for (auto& p : planes) p.plane = fitPlanePca(cloud, p.inliers);
  const double cos_merge = std::cos(params.merge_angle_deg * std::numbers::pi / 180.0);
  const auto threshold = static_cast<float>(params.distance_threshold_mm);
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < planes.size() && !changed; ++i) {
      for (std::size_t j = i + 1; j < planes.size() && !changed; ++j) {
        auto& a = planes[i];
        auto& b = planes[j];
        if (a.inliers.size() + b.inliers.size() < params.min_points) continue;
        if (std::abs(a.plane.normal.dot(b.plane.normal)) <= cos_merge) continue;
        const bool a_on_b = shareWithin(cloud, a.inliers, toLocal(cloud, b.plane), threshold) >=
                            params.merge_fraction;
        if (!a_on_b && shareWithin(cloud, b.inliers, toLocal(cloud, a.plane), threshold) <
                           params.merge_fraction)
          continue;
        std::vector<std::uint32_t> both;
        both.reserve(a.inliers.size() + b.inliers.size());
        std::merge(a.inliers.begin(), a.inliers.end(), b.inliers.begin(), b.inliers.end(),
                   std::back_inserter(both));
        a = makePlane(cloud, std::move(both));
        planes.erase(planes.begin() + static_cast<std::ptrdiff_t>(j));
        ++result.merged;
        changed = true;
      }
    }
    for (std::size_t i = 0; i < planes.size() && !changed; ++i) {
      if (planes[i].inliers.size() >= params.min_points) continue;
      result.unassigned += planes[i].inliers.size();
      planes.erase(planes.begin() + static_cast<std::ptrdiff_t>(i));
      ++result.removed;
      changed = true;
    }
  }
  std::stable_sort(planes.begin(), planes.end(), [](const auto& a, const auto& b) {
    return a.inliers.size() > b.inliers.size();
  });
}

PlaneSegmentationResult segmentPlanes(const Cloud& cloud, const PlaneSegmentationParams& params) {
  const Stopwatch clock;
  validate(params);
  if (cloud.size() < 3) throw Error(kStage, "the cloud has fewer than 3 points");
  if (cloud.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(kStage, "the cloud has more than 2^32 points");

  PlaneSegmentationResult result;
  std::mt19937_64 rng(params.seed);
  const auto threshold = static_cast<float>(params.distance_threshold_mm);
  const std::size_t min_candidate = std::max<std::size_t>(3, params.min_candidate_points);

  std::vector<std::uint32_t> pool(cloud.size());
  for (std::size_t i = 0; i < pool.size(); ++i) pool[i] = static_cast<std::uint32_t>(i);
  Subset subset;
  std::vector<std::uint8_t> taken(cloud.size(), 0);

  while (pool.size() >= std::max(params.min_points, min_candidate) &&
         result.planes.size() < params.max_planes) {
    // Score on a subset (with replacement: cheap, and unbiased for the inlier ratio).
    const std::size_t m = std::min(params.score_sample_points, pool.size());
    subset.resize(m);
    std::uniform_int_distribution<std::size_t> pick_pool(0, pool.size() - 1);
    for (std::size_t k = 0; k < m; ++k) subset.set(k, cloud.points[pool[pick_pool(rng)]]);

    std::uniform_int_distribution<std::size_t> pick(0, m - 1);
    const std::size_t head = m / 8;
    std::size_t best_count = 0;
    LocalPlane best{Eigen::Vector3f::UnitZ(), 0.0f};
    std::size_t budget = params.max_iterations;
    for (std::size_t it = 0; it < budget; ++it) {
      ++result.iterations;
      const Eigen::Vector3f p0 = subset.at(pick(rng));
      const Eigen::Vector3f p1 = subset.at(pick(rng));
      const Eigen::Vector3f p2 = subset.at(pick(rng));
      const Eigen::Vector3f e1 = p1 - p0, e2 = p2 - p0;
      Eigen::Vector3f normal = e1.cross(e2);
      const float area2 = normal.norm();
      // Collinear or repeated samples span no plane (eq. 1 is undefined).
      if (!(area2 > 1e-6f * e1.norm() * e2.norm())) continue;
      normal /= area2;
      const float offset = -normal.dot(p0);
      // Bail out early when the first eighth of the subset already shows the candidate to
      // be far worse than the best (most hypotheses are, once a good one is known).
      std::size_t count = subset.count(normal, offset, threshold, 0, head);
      if (8 * count * 2 < best_count) continue;
      count += subset.count(normal, offset, threshold, head, m);
      if (count > best_count) {
        best_count = count;
        best = {normal, offset};
        const double omega =
            std::max(params.min_inlier_ratio, static_cast<double>(count) / static_cast<double>(m));
        budget = std::min(params.max_iterations, ransacIterations(params.confidence, omega));
      }
    }
    if (best_count < 3) break;

    // Confirm on all unassigned points, refit by PCA, and take the refit plane's inliers.
    std::vector<std::uint32_t> inliers = inliersOf(cloud, pool, best, threshold, params.threads);
    for (int round = 0; round < 2 && inliers.size() >= 3; ++round)
      inliers = inliersOf(cloud, pool, toLocal(cloud, fitPlanePca(cloud, inliers)), threshold,
                          params.threads);
    if (inliers.size() < min_candidate) break;

    for (const auto i : inliers) taken[i] = 1;
    std::erase_if(pool, [&](std::uint32_t i) { return taken[i] != 0; });
    result.planes.push_back(makePlane(cloud, std::move(inliers)));
  }
  result.unassigned = pool.size();
  if (result.planes.size() == params.max_planes && pool.size() >= params.min_points)
    result.warnings.push_back("stopped at max_planes = " + std::to_string(params.max_planes) +
                              " with " + std::to_string(pool.size()) + " points unassigned");

  optimizePlanes(cloud, params, result);
  if (result.planes.empty())
    result.warnings.push_back("no plane with at least " + std::to_string(params.min_points) +
                              " points");
  result.elapsed_ms = clock.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
