// Denoising after the alpha-shape paper (improved-alpha-shape-tower-sections, Sec. 2.2):
// Gaussian kernel density ρ_i (eq. 2), density-adaptive radius r_i (eq. 3), Euclidean
// distance d_ij (eq. 4), seeds in density order. The paper picks later seeds at random;
// we keep density order throughout so the result is reproducible. σ_p, "the standard
// deviation of point density" in the paper, is taken as the median nearest-neighbour
// distance of the surfaces (outliers excluded, see spacingScale): the robust scale of
// the point spacing, so that r = 3σ_p links neighbours.
// The ground (a RANSAC plane on the low points) is removed first: through the supports
// it touches the segment, and any Euclidean scheme would merge them. The supports are
// cut from the segment's clusters afterwards, by height, where clutter cannot mislead.
#include "engine/preprocess/Denoise.h"

#include "engine/core/Error.h"
#include "engine/core/Polygon2d.h"
#include "engine/core/Statistics.h"
#include "engine/core/Stopwatch.h"
#include "engine/preprocess/RadixSort.h"
#include "engine/spatial/KdTree.h"
#include "engine/spatial/Parallel.h"

#include <omp.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <span>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "preprocess.denoise";
// Cell of the spatial query order; any size near the spacing keeps queries cache-local.
constexpr double kOrderCellMm = 16.0;
// Samples for quantiles, RANSAC and σ_p: enough for stable statistics, cheap at 100M.
constexpr std::size_t kSampleLimit = 200000;

std::size_t strideFor(std::size_t n, std::size_t limit) {
  return std::max<std::size_t>(1, n / limit);
}

void validate(const Cloud& cloud, const DenoiseParams& p) {
  if (cloud.empty()) throw Error(kStage, "empty cloud");
  if (cloud.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(kStage, "more than 2^32 points");
  if (p.k_neighbours < 1) throw Error(kStage, "k_neighbours must be at least 1");
  if (!(p.radius_factor > 0.0)) throw Error(kStage, "radius_factor must be positive");
  if (p.min_cluster_fraction < 0.0 || p.attach_gap_mm < 0.0 || p.min_body_spread_mm < 0.0 ||
      p.link_gap_factor < 0.0)
    throw Error(kStage,
                "cluster fraction, attach gap, link gap and body spread must not be negative");
  if (p.ground.enabled &&
      (!(p.ground.band_mm > 0.0) || !(p.ground.search_height_mm > 0.0) || p.ground.iterations < 1))
    throw Error(kStage, "ground band, search height and iterations must be positive");
  if (p.supports.enabled && (!(p.supports.slice_mm > 0.0) || !(p.supports.cell_mm > 0.0) ||
                             p.supports.min_cell_points < 1 || !(p.supports.jump_ratio > 1.0) ||
                             p.supports.face_slab_mm < 0.0))
    throw Error(kStage,
                "support slice, cell size and cell points must be positive, the jump "
                "ratio above 1 and the face slab not negative");
}

struct GroundFit {
  bool found = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // up
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // local frame
  double rms = 0.0;
};

// RANSAC on a sample of the low points, then a PCA refit on its inliers.
GroundFit fitGround(const Cloud& cloud, const GroundParams& g, std::uint64_t seed,
                    std::vector<std::string>& warnings) {
  const std::size_t n = cloud.size();
  const std::size_t stride = strideFor(n, kSampleLimit);
  std::vector<double> zs;
  for (std::size_t i = 0; i < n; i += stride) zs.push_back(cloud.points[i].z());
  const double z_low = quantile(zs, 0.01) + g.search_height_mm;
  std::vector<Eigen::Vector3d> low;
  for (std::size_t i = 0; i < n; i += stride)
    if (cloud.points[i].z() <= z_low) low.push_back(cloud.points[i].cast<double>());
  GroundFit fit;
  if (low.size() < 3) return fit;

  const double cos_tilt = std::cos(g.max_tilt_deg * std::numbers::pi / 180.0);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, low.size() - 1);
  std::size_t best = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ(), best_p = Eigen::Vector3d::Zero();
  for (int it = 0; it < g.iterations; ++it) {
    const Eigen::Vector3d& a = low[pick(rng)];
    const Eigen::Vector3d& b = low[pick(rng)];
    const Eigen::Vector3d& c = low[pick(rng)];
    Eigen::Vector3d nrm = (b - a).cross(c - a);
    if (nrm.norm() < 1e-9) continue;
    nrm.normalize();
    if (nrm.z() < 0) nrm = -nrm;
    if (nrm.z() < cos_tilt) continue;
    std::size_t count = 0;
    for (const auto& p : low) count += std::abs(nrm.dot(p - a)) <= g.band_mm;
    if (count > best) {
      best = count;
      best_n = nrm;
      best_p = a;
    }
  }
  if (static_cast<double>(best) < g.min_inlier_fraction * static_cast<double>(low.size()))
    return fit;

  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> in;
  for (const auto& p : low)
    if (std::abs(best_n.dot(p - best_p)) <= g.band_mm) in.push_back(p);
  for (const auto& p : in) mean += p;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : in) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d nrm = eig.eigenvectors().col(0);
  if (nrm.z() < 0) nrm = -nrm;
  if (nrm.z() < cos_tilt) return fit;

  // Ground is a filled plane; the lowest plane of a cropped scan is the segment's lower
  // face, a thin ring with chamber walls, which covers little of its bounding box.
  std::vector<double> gx, gy;
  for (const auto& p : in) {
    gx.push_back(p.x());
    gy.push_back(p.y());
  }
  const Eigen::Vector2d lo(quantile(gx, 0.01), quantile(gy, 0.01));
  const Eigen::Vector2d hi(quantile(gx, 0.99), quantile(gy, 0.99));
  const Eigen::Vector2d span = (hi - lo).cwiseMax(1.0);
  // Cells of coverage_cell_mm, finer on a small plane (a twentieth of its shorter side)
  // and coarser on a huge one (at most ~4M cells).
  const double cell =
      std::max(std::min(g.coverage_cell_mm, span.minCoeff() / 20.0), std::sqrt(span.prod() / 4e6));
  const auto cx = static_cast<std::size_t>(span.x() / cell) + 1;
  const auto cy = static_cast<std::size_t>(span.y() / cell) + 1;
  std::vector<std::uint8_t> covered(cx * cy, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    if (std::abs(nrm.dot(p - mean)) > g.band_mm) continue;
    const Eigen::Vector2d c = (p.head<2>() - lo) / cell;
    if (c.x() < 0 || c.y() < 0 || c.x() >= double(cx) || c.y() >= double(cy)) continue;
    covered[static_cast<std::size_t>(c.x()) + cx * static_cast<std::size_t>(c.y())] = 1;
  }
  const double coverage =
      static_cast<double>(std::count(covered.begin(), covered.end(), 1)) / double(covered.size());
  if (coverage < g.min_coverage) {
    warnings.push_back("lowest plane covers " + std::to_string(int(100 * coverage)) +
                       " % of its extent: taken for the segment's face, not ground, and kept");
    return fit;
  }
  double ss = 0.0;
  for (const auto& p : in) ss += std::pow(nrm.dot(p - mean), 2);
  fit.found = true;
  fit.normal = nrm;
  fit.point = mean;
  fit.rms = std::sqrt(ss / static_cast<double>(in.size()));
  return fit;
}

// Height above the ground of the lowest slice where the segment's occupancy begins, less
// one slice; 0 when nothing should be cut.
double supportCut(const Cloud& cloud, const std::vector<std::uint32_t>& work,
                  const std::vector<double>& height, const SupportParams& s, double base_mm,
                  int threads) {
  if (work.empty()) return 0.0;
  Eigen::Vector2f lo(cloud.points[work[0]].x(), cloud.points[work[0]].y()), hi = lo;
  double top = 0.0;
  for (std::size_t w = 0; w < work.size(); ++w) {
    const auto& p = cloud.points[work[w]];
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
    top = std::max(top, height[w]);
  }
  const auto ncx = static_cast<std::uint64_t>(std::floor((hi.x() - lo.x()) / s.cell_mm)) + 1;
  const auto ncy = static_cast<std::uint64_t>(std::floor((hi.y() - lo.y()) / s.cell_mm)) + 1;
  const auto slices = static_cast<std::uint64_t>(std::floor((top - base_mm) / s.slice_mm)) + 1;
  if (static_cast<double>(ncx) * static_cast<double>(ncy) * static_cast<double>(slices) > 0x1p62)
    return 0.0;
  std::vector<KeyIndex> keys(work.size());
  const auto m = static_cast<std::ptrdiff_t>(work.size());
#pragma omp parallel for num_threads(threadsFor(work.size(), kParallelMinCheap, threads)) \
    schedule(static)
  for (std::ptrdiff_t w = 0; w < m; ++w) {
    const auto& p = cloud.points[work[w]];
    const auto cx = std::min(ncx - 1, static_cast<std::uint64_t>((p.x() - lo.x()) / s.cell_mm));
    const auto cy = std::min(ncy - 1, static_cast<std::uint64_t>((p.y() - lo.y()) / s.cell_mm));
    const auto sl = std::min(
        slices - 1, static_cast<std::uint64_t>(std::max(0.0, height[w] - base_mm) / s.slice_mm));
    keys[w] = {cx + ncx * (cy + ncy * sl), 0};
  }
  radixSortByKey(keys, ncx * ncy * slices - 1, threads);
  // A cell counts when it holds min_cell_points.
  std::vector<double> occupancy(slices, 0.0);
  for (std::size_t i = 0, run = 0; i < keys.size(); i = run) {
    while (run < keys.size() && keys[run].key == keys[i].key) ++run;
    if (run - i >= static_cast<std::size_t>(s.min_cell_points))
      occupancy[keys[i].key / (ncx * ncy)] += 1.0;
  }
  // Supports fill a few cells of each slice; the segment's lowest slab (its face ring,
  // walls and chamber walls) many more, however sparsely its walls are scanned higher up.
  std::size_t first = 1;
  double below = occupancy[0];
  while (first < occupancy.size() && !(occupancy[first] >= s.jump_ratio * below && below > 0.0)) {
    below = std::max(below, occupancy[first]);
    ++first;
  }
  if (first >= occupancy.size() || first < 2) return 0.0;
  return base_mm + static_cast<double>(first - 1) * s.slice_mm;
}

struct Clusters {
  std::vector<std::int32_t> label;  // per working position
  std::vector<std::size_t> size;
  std::vector<Eigen::AlignedBox3f> box;
};

// Region growing over the directed radius graph (j → q when d_jq ≤ r_j), seeds in order.
Clusters growClusters(const std::vector<std::uint32_t>& seeds,
                      const std::vector<std::span<const std::uint32_t>>& adjacency,
                      const std::vector<LocalPoint>& points) {
  Clusters c;
  c.label.assign(points.size(), -1);
  std::vector<std::uint32_t> queue;
  for (const std::uint32_t s : seeds) {
    if (c.label[s] >= 0) continue;
    const auto id = static_cast<std::int32_t>(c.size.size());
    Eigen::AlignedBox3f box(points[s]);
    queue.assign(1, s);
    c.label[s] = id;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      for (const std::uint32_t q : adjacency[queue[head]]) {
        if (c.label[q] >= 0) continue;
        c.label[q] = id;
        box.extend(points[q]);
        queue.push_back(q);
      }
    }
    c.size.push_back(queue.size());
    c.box.push_back(box);
  }
  return c;
}

// The surfaces' nearest-neighbour distance, robust to outliers even where they outnumber
// surface points (uniform outliers keep a voxel each when the surfaces are downsampled):
// the mode of the distances on a log scale (1/8-octave bins, summed over 3), then the
// median of the distances up to twice that mode.
double spacingScale(const std::vector<double>& nn_dist) {
  const auto [lo_it, hi_it] = std::minmax_element(nn_dist.begin(), nn_dist.end());
  const double lo = std::log2(*lo_it);
  constexpr double kBinsPerOctave = 8.0;
  const auto bins = static_cast<std::size_t>((std::log2(*hi_it) - lo) * kBinsPerOctave) + 1;
  std::vector<std::size_t> hist(bins + 2, 0);
  for (const double d : nn_dist)
    ++hist[1 + static_cast<std::size_t>((std::log2(d) - lo) * kBinsPerOctave)];
  std::size_t peak = 1, best = 0;
  for (std::size_t b = 1; b <= bins; ++b) {
    const std::size_t around = hist[b - 1] + hist[b] + hist[b + 1];
    if (around > best) {
      best = around;
      peak = b;
    }
  }
  const double mode = std::exp2(lo + (static_cast<double>(peak - 1) + 0.5) / kBinsPerOctave);
  std::vector<double> near;
  for (const double d : nn_dist)
    if (d <= 2.0 * mode) near.push_back(d);
  return quantile(near, 0.5);
}

// The largest cluster that is a body rather than a sheet (walls, ground leftovers): its
// smallest principal standard deviation reaches min_spread_mm.
std::size_t segmentCluster(const Clusters& c, const std::vector<LocalPoint>& points,
                           double min_spread_mm, std::vector<std::string>& warnings) {
  std::vector<std::size_t> by_size(c.size.size());
  std::iota(by_size.begin(), by_size.end(), std::size_t{0});
  std::stable_sort(by_size.begin(), by_size.end(),
                   [&](std::size_t a, std::size_t b) { return c.size[a] > c.size[b]; });
  // Moments of the few largest clusters only; the rest are far too small to matter.
  const std::size_t candidates = std::min<std::size_t>(by_size.size(), 8);
  std::vector<int> slot(c.size.size(), -1);
  for (std::size_t i = 0; i < candidates; ++i) slot[by_size[i]] = static_cast<int>(i);
  std::vector<Eigen::Vector3d> sum(candidates, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> sq(candidates, Eigen::Matrix3d::Zero());
  // Moments about the first point keep the sums small and well conditioned.
  const Eigen::Vector3d ref = points[0].cast<double>();
  for (std::size_t o = 0; o < points.size(); ++o) {
    const int s = slot[static_cast<std::size_t>(c.label[o])];
    if (s < 0) continue;
    const Eigen::Vector3d d = points[o].cast<double>() - ref;
    sum[s] += d;
    sq[s] += d * d.transpose();
  }
  for (std::size_t i = 0; i < candidates; ++i) {
    const auto count = static_cast<double>(c.size[by_size[i]]);
    const Eigen::Vector3d mean = sum[i] / count;
    const Eigen::Matrix3d cov = sq[i] / count - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov, Eigen::EigenvaluesOnly);
    if (std::sqrt(std::max(0.0, eig.eigenvalues()(0))) >= min_spread_mm) return by_size[i];
  }
  warnings.push_back("no cluster is thick enough to be the segment; kept the largest");
  return by_size[0];
}

// Clusters joined to `main` through chains of clusters of at least min_size points whose
// points come within gap_mm of each other. The test runs on one representative point per
// cluster and cell of gap_mm / 4, so gaps are seen a little smaller than they are.
std::vector<std::uint8_t> linkedClusters(const Clusters& c, const std::vector<LocalPoint>& points,
                                         std::size_t main, double min_size, double gap_mm,
                                         int threads) {
  std::vector<std::uint8_t> linked(c.size.size(), 0);
  linked[main] = 1;
  if (!(gap_mm > 0.0)) return linked;
  const double cell = gap_mm / 4.0;
  Eigen::AlignedBox3f box;
  for (const auto& b : c.box) box.extend(b);
  const Eigen::Array3d span = (box.max() - box.min()).cast<double>().array() / cell + 1.0;
  if (span.prod() * static_cast<double>(c.size.size()) > 0x1p62) return linked;
  const auto nx = static_cast<std::uint64_t>(span.x()), ny = static_cast<std::uint64_t>(span.y());
  std::vector<std::pair<std::uint64_t, std::uint32_t>> cells;  // (cluster, cell) key, point
  for (std::size_t o = 0; o < points.size(); ++o) {
    const auto id = static_cast<std::size_t>(c.label[o]);
    if (static_cast<double>(c.size[id]) < min_size) continue;
    const Eigen::Array3d g = (points[o] - box.min()).cast<double>().array() / cell;
    const std::uint64_t key =
        static_cast<std::uint64_t>(g.x()) +
        nx * (static_cast<std::uint64_t>(g.y()) + ny * static_cast<std::uint64_t>(g.z()));
    cells.emplace_back(key * c.size.size() + id, static_cast<std::uint32_t>(o));
  }
  std::sort(cells.begin(), cells.end());
  std::vector<LocalPoint> reps;
  std::vector<std::uint32_t> rep_cluster;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0 && cells[i].first == cells[i - 1].first) continue;
    reps.push_back(points[cells[i].second]);
    rep_cluster.push_back(static_cast<std::uint32_t>(c.label[cells[i].second]));
  }
  if (reps.empty()) return linked;
  const KdTree tree(reps);
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> edges(
      static_cast<std::size_t>(threads));
  const auto m = static_cast<std::ptrdiff_t>(reps.size());
#pragma omp parallel num_threads(threadsFor(reps.size(), kParallelMinQueries, threads))
  {
    Neighbours nb;
    auto& mine = edges[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::ptrdiff_t r = 0; r < m; ++r) {
      (void)tree.radius(reps[static_cast<std::size_t>(r)], static_cast<float>(gap_mm), nb, false);
      for (const std::uint32_t q : nb.indices)
        if (rep_cluster[q] > rep_cluster[static_cast<std::size_t>(r)])
          mine.emplace_back(rep_cluster[static_cast<std::size_t>(r)], rep_cluster[q]);
    }
  }
  std::vector<std::uint32_t> parent(c.size.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto root = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& list : edges)
    for (const auto& [a, b] : list) parent[root(a)] = root(b);
  const std::uint32_t segment = root(static_cast<std::uint32_t>(main));
  for (std::uint32_t i = 0; i < parent.size(); ++i) linked[i] = root(i) == segment;
  return linked;
}

double heightAbove(const GroundFit& ground, const Cloud& cloud, std::uint32_t i) {
  return ground.normal.dot(cloud.points[i].cast<double>() - ground.point);
}

// Step 1: the ground plane found and its points left out. Returns the indices above it.
std::vector<std::uint32_t> removeGround(const Cloud& cloud, const DenoiseParams& params,
                                        GroundFit& ground, DenoiseResult& out) {
  const std::size_t n = cloud.size();
  std::vector<std::uint32_t> work;
  if (params.ground.enabled) ground = fitGround(cloud, params.ground, params.seed, out.warnings);
  const bool ground_warned = !out.warnings.empty();
  if (ground.found) {
    for (std::uint32_t i = 0; i < n; ++i)
      if (heightAbove(ground, cloud, i) > params.ground.band_mm) work.push_back(i);
    out.ground_found = true;
    out.ground.normal = ground.normal;
    out.ground.point_mm = cloud.origin_mm + ground.point;
    out.ground.rms_mm = ground.rms;
    out.ground.inliers = n - work.size();
    out.ground_points = n - work.size();
  } else {
    work.resize(n);
    std::iota(work.begin(), work.end(), 0u);
    if (params.ground.enabled && !ground_warned)
      out.warnings.push_back("no ground plane found; none removed");
  }
  return work;
}

// Step 2: the working copy in spatial order, so neighbour queries touch nearby memory.
// `work` is reordered alike: work[o] is the cloud index of working point o.
std::vector<LocalPoint> spatialCopy(const Cloud& cloud, std::vector<std::uint32_t>& work,
                                    int threads) {
  std::vector<LocalPoint> wp(work.size());
  for (std::size_t w = 0; w < work.size(); ++w) wp[w] = cloud.points[work[w]];
  const std::vector<std::uint32_t> order = spatialOrder(wp, kOrderCellMm, threads);
  std::vector<std::uint32_t> ids(work.size());
  for (std::size_t o = 0; o < order.size(); ++o) {
    ids[o] = work[order[o]];
    wp[o] = cloud.points[ids[o]];
  }
  work.swap(ids);
  return wp;
}

// σ_p: the robust distance to the nearest other point, on an even sample.
double pointSpacing(const KdTree& tree, const std::vector<LocalPoint>& wp, int threads) {
  const std::size_t stride = strideFor(wp.size(), kSampleLimit);
  std::vector<double> nn_dist((wp.size() + stride - 1) / stride);
  const auto ns = static_cast<std::ptrdiff_t>(nn_dist.size());
#pragma omp parallel for num_threads(threadsFor(nn_dist.size(), kParallelMinQueries, threads)) \
    schedule(static)
  for (std::ptrdiff_t s = 0; s < ns; ++s) {
    std::uint32_t idx[2];
    float d2[2];
    const std::size_t found = tree.knn(wp[static_cast<std::size_t>(s) * stride], 2, idx, d2);
    nn_dist[s] = found == 2 ? std::sqrt(static_cast<double>(d2[1])) : 0.0;
  }
  std::erase_if(nn_dist, [](double d) { return !(d > 0.0); });
  if (nn_dist.empty()) throw Error(kStage, "every point coincides with another");
  return spacingScale(nn_dist);
}

// Step 3: ρ_i over the k nearest other points (eq. 2). Neighbours beyond 1.5·base_r, the
// largest possible radius, add under exp(−10) each, so the search stops there.
std::vector<double> densities(const KdTree& tree, const std::vector<LocalPoint>& wp, std::size_t k,
                              double sigma, double base_r, int threads) {
  const auto bound = static_cast<float>(std::max(1.5 * base_r, 4.5 * sigma));
  const double inv2s2 = 1.0 / (2.0 * sigma * sigma);
  const auto m = static_cast<std::ptrdiff_t>(wp.size());
  std::vector<double> rho(wp.size());
#pragma omp parallel num_threads(threadsFor(wp.size(), kParallelMinQueries, threads))
  {
    std::vector<std::uint32_t> idx(k + 1);
    std::vector<float> d2(k + 1);
#pragma omp for schedule(static)
    for (std::ptrdiff_t o = 0; o < m; ++o) {
      const std::size_t found = tree.knnWithin(wp[o], k + 1, bound, idx.data(), d2.data());
      double sum = 0.0;
      for (std::size_t j = 1; j < found; ++j) sum += std::exp(-static_cast<double>(d2[j]) * inv2s2);
      rho[o] = sum;
    }
  }
  return rho;
}

// r_i (eq. 3): base_r, up to half as much again where the density is low.
std::vector<float> adaptiveRadii(const std::vector<double>& rho, double rho_max, double base_r) {
  std::vector<float> radius(rho.size());
  for (std::size_t o = 0; o < rho.size(); ++o)
    radius[o] = static_cast<float>(
        base_r * (1.0 + 0.5 * (rho_max > 0.0 ? (rho_max - rho[o]) / rho_max : 1.0)));
  return radius;
}

// The directed radius graph j → q for d_jq ≤ r_j. Each thread keeps the edges of its
// contiguous range, so nothing is copied and the layout does not depend on the thread
// count; `adjacency` points into `part`.
struct RadiusGraph {
  std::vector<std::vector<std::uint32_t>> part;
  std::vector<std::span<const std::uint32_t>> adjacency;
};

RadiusGraph radiusGraph(const KdTree& tree, const std::vector<LocalPoint>& wp,
                        const std::vector<float>& radius, int threads) {
  RadiusGraph g;
  g.part.resize(static_cast<std::size_t>(threads));
  g.adjacency.resize(wp.size());
#pragma omp parallel num_threads(threadsFor(wp.size(), kParallelMinQueries, threads))
  {
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t begin = wp.size() * t / nt, end = wp.size() * (t + 1) / nt;
    Neighbours nb;
    auto& mine = g.part[t];
    std::vector<std::size_t> first(end - begin + 1, 0);
    for (std::size_t o = begin; o < end; ++o) {
      (void)tree.radius(wp[o], radius[o], nb, false);
      for (const std::uint32_t q : nb.indices)
        if (q != o) mine.push_back(q);
      first[o - begin + 1] = mine.size();
    }
    for (std::size_t o = begin; o < end; ++o)
      g.adjacency[o] = {mine.data() + first[o - begin], first[o - begin + 1] - first[o - begin]};
  }
  return g;
}

// Step 4: seeds in decreasing density, ties by input index.
std::vector<std::uint32_t> seedOrder(const std::vector<double>& rho,
                                     const std::vector<std::uint32_t>& work) {
  std::vector<std::uint32_t> seeds(rho.size());
  std::iota(seeds.begin(), seeds.end(), 0u);
  std::sort(seeds.begin(), seeds.end(), [&](std::uint32_t a, std::uint32_t b) {
    return rho[a] > rho[b] || (rho[a] == rho[b] && work[a] < work[b]);
  });
  return seeds;
}

// Step 5: the clusters kept with the segment's own `main`: those linked to it, and the
// sizeable ones inside its grown box.
std::vector<std::uint8_t> keptClusters(const Clusters& clusters, const std::vector<LocalPoint>& wp,
                                       std::size_t main, double sigma, const DenoiseParams& params,
                                       int threads) {
  Eigen::AlignedBox3f grown = clusters.box[main];
  const auto gap = static_cast<float>(params.attach_gap_mm);
  grown.min().array() -= gap;
  grown.max().array() += gap;
  const double min_size = params.min_cluster_fraction * static_cast<double>(clusters.size[main]);
  std::vector<std::uint8_t> keep_cluster =
      linkedClusters(clusters, wp, main, min_size, params.link_gap_factor * sigma, threads);
  for (std::size_t c = 0; c < clusters.size.size(); ++c)
    keep_cluster[c] = keep_cluster[c] || (static_cast<double>(clusters.size[c]) >= min_size &&
                                          grown.contains(clusters.box[c]));
  return keep_cluster;
}

// Step 6: supports touch the segment, so they are cut from its clusters by height;
// clutter, a hall wall and the like are separate clusters by now and cannot mislead.
void cutSupports(const Cloud& cloud, const GroundFit& ground,
                 const std::vector<std::uint32_t>& work, const DenoiseParams& params, int threads,
                 DenoiseResult& out) {
  std::vector<double> height(out.kept.size());
  for (std::size_t w = 0; w < out.kept.size(); ++w)
    height[w] = heightAbove(ground, cloud, out.kept[w]);
  const double cut =
      supportCut(cloud, out.kept, height, params.supports, params.ground.band_mm, threads);
  if (!(cut > 0.0)) return;
  std::size_t kept = 0;
  for (std::size_t w = 0; w < out.kept.size(); ++w)
    if (height[w] >= cut) out.kept[kept++] = out.kept[w];
  out.support_points = out.kept.size() - kept;
  out.kept.resize(kept);
  out.support_cut_mm = cut;
  // The lower face rests on the supports, whose shadows break it into pieces too small
  // to cluster with the segment: the slab above the cut keeps every point inside the
  // convex outline of the segment's kept points there.
  const double slab_top = cut + params.supports.face_slab_mm;
  std::vector<Eigen::Vector2d> slab;
  std::vector<std::uint8_t> is_kept(cloud.size(), 0);
  for (const std::uint32_t i : out.kept) {
    is_kept[i] = 1;
    const double h = heightAbove(ground, cloud, i);
    if (h >= cut && h < slab_top) slab.push_back(cloud.points[i].head<2>().cast<double>());
  }
  const std::vector<Eigen::Vector2d> hull = convexHull(std::move(slab));
  std::size_t added = 0;
  for (const std::uint32_t i : work) {
    if (is_kept[i]) continue;
    const double h = heightAbove(ground, cloud, i);
    if (h >= cut && h < slab_top && insideConvex(hull, cloud.points[i].head<2>().cast<double>())) {
      out.kept.push_back(i);
      ++added;
    }
  }
  if (added > 0) std::sort(out.kept.begin(), out.kept.end());
}

// The cluster figures of the result, and a warning when the segment is a small share.
void summarise(const Clusters& clusters, const std::vector<std::uint8_t>& keep_cluster,
               std::size_t main, std::size_t working, std::size_t input, DenoiseResult& out) {
  out.cluster_count = clusters.size.size();
  out.kept_clusters =
      static_cast<std::size_t>(std::count(keep_cluster.begin(), keep_cluster.end(), 1));
  out.cluster_sizes = clusters.size;
  std::sort(out.cluster_sizes.begin(), out.cluster_sizes.end(), std::greater<>());
  if (out.cluster_sizes.size() > 32) out.cluster_sizes.resize(32);
  out.removed_fraction = 1.0 - static_cast<double>(out.kept.size()) / static_cast<double>(input);
  // Hall walls and clutter may well outnumber the segment; a tenth is suspicious.
  if (static_cast<double>(clusters.size[main]) < 0.1 * static_cast<double>(working))
    out.warnings.push_back(
        "the segment's cluster holds under a tenth of the points above the ground: it may "
        "be split, or the scan mostly clutter");
}

}  // namespace

DenoiseResult denoise(const Cloud& cloud, const DenoiseParams& params) {
  const Stopwatch clock;
  validate(cloud, params);
  const int threads = std::max(1, params.threads);
  DenoiseResult out;
  out.input_points = cloud.size();

  GroundFit ground;
  std::vector<std::uint32_t> work = removeGround(cloud, params, ground, out);
  const auto k = static_cast<std::size_t>(params.k_neighbours);
  if (work.size() < k + 1)
    throw Error(kStage,
                "only " + std::to_string(work.size()) + " points left above the ground to cluster");
  const std::vector<LocalPoint> wp = spatialCopy(cloud, work, threads);
  const KdTree tree(wp);
  const double sigma = pointSpacing(tree, wp, threads);
  out.sigma_p_mm = sigma;

  const double base_r = params.radius_factor * sigma;
  const std::vector<double> rho = densities(tree, wp, k, sigma, base_r, threads);
  const double rho_max = *std::max_element(rho.begin(), rho.end());
  out.rho_max = rho_max;
  Clusters clusters;
  {
    const std::vector<float> radius = adaptiveRadii(rho, rho_max, base_r);
    const auto [rmin, rmax] = std::minmax_element(radius.begin(), radius.end());
    out.min_radius_mm = *rmin;
    out.max_radius_mm = *rmax;
    const RadiusGraph graph = radiusGraph(tree, wp, radius, threads);
    clusters = growClusters(seedOrder(rho, work), graph.adjacency, wp);
  }

  const std::size_t main = segmentCluster(clusters, wp, params.min_body_spread_mm, out.warnings);
  const std::vector<std::uint8_t> keep_cluster =
      keptClusters(clusters, wp, main, sigma, params, threads);
  for (std::size_t o = 0; o < wp.size(); ++o)
    if (keep_cluster[static_cast<std::size_t>(clusters.label[o])]) out.kept.push_back(work[o]);
  std::sort(out.kept.begin(), out.kept.end());
  if (ground.found && params.supports.enabled)
    cutSupports(cloud, ground, work, params, threads, out);

  summarise(clusters, keep_cluster, main, wp.size(), cloud.size(), out);
  out.elapsed_ms = clock.elapsedMs();
  return out;
}

}  // namespace towerscan::engine
