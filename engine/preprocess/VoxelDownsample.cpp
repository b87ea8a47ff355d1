// Voxel downsampling on 64-bit keys. The curvature-adaptive variant follows the
// alpha-shape paper's "curvature-adaptive voxel filtering" (Sec. 2.2); the curvature is
// Pauly et al.'s surface variation λ0/(λ0+λ1+λ2) of the local covariance.
#include "engine/preprocess/VoxelDownsample.h"

#include "engine/core/Error.h"
#include "engine/core/HugePages.h"
#include "engine/core/Stopwatch.h"
#include "engine/spatial/KdTree.h"
#include "engine/spatial/Parallel.h"

#include <omp.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "preprocess.voxel";
// Radius, in coarse leaves, of the neighbourhood whose PCA gives a voxel's curvature.
constexpr double kNeighbourhoodLeaves = 4.0;
// leafForVoxelBudget measures the area at up to 2^5 = 32 finest leaves (640 mm at 20 mm):
// coarser voxels merge a plate's two faces and its ribs.
constexpr int kAreaLevels = 5;

// A regular grid over the cloud's local bounds; key = ix + nx·(iy + ny·iz).
struct Grid {
  Eigen::Vector3d lo;
  double inv_leaf = 1.0;
  std::int64_t nx = 1, ny = 1, nz = 1;

  Grid(const Eigen::Vector3d& lo_mm, const Eigen::Vector3d& hi_mm, double leaf_mm)
      : lo(lo_mm), inv_leaf(1.0 / leaf_mm) {
    const Eigen::Vector3d cells = ((hi_mm - lo_mm) * inv_leaf).array().floor() + 1.0;
    if (cells.prod() > 0x1p62)
      throw Error(kStage, "voxel grid of " + std::to_string(cells.prod()) +
                              " cells exceeds 2^62; raise leaf_mm");
    nx = static_cast<std::int64_t>(cells.x());
    ny = static_cast<std::int64_t>(cells.y());
    nz = static_cast<std::int64_t>(cells.z());
  }
  [[nodiscard]] std::uint64_t key(const LocalPoint& p) const {
    // Truncation is floor for the offsets ≥ 0, and both clamp the others to 0; floor() was
    // a libm call a coordinate (no SSE4.1 rounding in this build's instruction set).
    auto cell = [&](int axis, std::int64_t n) {
      const auto c = static_cast<std::int64_t>((p[axis] - lo[axis]) * inv_leaf);
      return std::clamp<std::int64_t>(c, 0, n - 1);
    };
    return static_cast<std::uint64_t>(cell(0, nx) + nx * (cell(1, ny) + ny * cell(2, nz)));
  }
};

struct LocalBounds {
  Eigen::Vector3d lo, hi;
};

LocalBounds checkedBounds(const Cloud& cloud, int threads) {
  if (cloud.empty()) throw Error(kStage, "empty cloud");
  if (cloud.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(kStage, "more than 2^32 points");
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  bool finite = true;
  const auto n = static_cast<std::ptrdiff_t>(cloud.size());
#pragma omp parallel num_threads(threadsFor(cloud.size(), kParallelMinCheap, threads))
  {
    Eigen::Vector3f tlo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector3f thi = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
    bool tfinite = true;
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      const auto& p = cloud.points[i];
      tfinite = tfinite && p.allFinite();
      tlo = tlo.cwiseMin(p);
      thi = thi.cwiseMax(p);
    }
#pragma omp critical
    {
      lo = lo.cwiseMin(tlo);
      hi = hi.cwiseMax(thi);
      finite = finite && tfinite;
    }
  }
  if (!finite) throw Error(kStage, "non-finite coordinates");
  return {lo.cast<double>(), hi.cast<double>()};
}

void checkLeaf(double leaf_mm, const char* name) {
  if (!(leaf_mm > 0.0) || !std::isfinite(leaf_mm))
    throw Error(kStage, std::string(name) + " must be positive, got " + std::to_string(leaf_mm));
}

// Open-addressing map from a voxel key to a dense id in first-seen order, with each id's
// point count. Debian's Boost (1.74) has no flat hash map yet (unordered_flat_map is 1.81),
// and std::unordered_map would allocate a node per voxel.
class KeyTable {
 public:
  static constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();

  KeyTable() { rehash(std::size_t{1} << 10); }
  // A scan's outliers make a million voxels, far beyond the caches: the key's home slot is
  // fetched a few points before idOf needs it.
  void prefetch(std::uint64_t key) const { __builtin_prefetch(&slots_[home(key)], 1); }
  std::uint32_t idOf(std::uint64_t key) {
    for (std::size_t slot = home(key);; slot = (slot + 1) & mask_) {
      Slot& s = slots_[slot];
      if (s.key == key) {
        ++s.count;
        return s.id;
      }
      if (s.key != kEmpty) continue;
      if (2 * (keys_.size() + 1) > slots_.size()) {
        rehash(2 * slots_.size());
        return idOf(key);
      }
      s = {key, static_cast<std::uint32_t>(keys_.size()), 1};
      keys_.push_back(key);
      return s.id;
    }
  }
  [[nodiscard]] const std::vector<std::uint64_t>& keys() const { return keys_; }
  [[nodiscard]] std::vector<std::uint32_t> counts() const {
    std::vector<std::uint32_t> out(keys_.size(), 0);
    for (const Slot& s : slots_)
      if (s.key != kEmpty) out[s.id] = s.count;
    return out;
  }

 private:
  // The count beside the key: one cache line a point.
  struct Slot {
    std::uint64_t key = kEmpty;
    std::uint32_t id = 0;
    std::uint32_t count = 0;
  };
  [[nodiscard]] std::size_t home(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> shift_);  // Fibonacci
  }
  void rehash(std::size_t size) {
    std::vector<Slot> old = std::move(slots_);
    slots_ = hugeVector<Slot>(size);
    mask_ = size - 1;
    shift_ = 64 - std::countr_zero(size);
    for (const Slot& s : old) {
      if (s.key == kEmpty) continue;
      std::size_t slot = home(s.key);
      while (slots_[slot].key != kEmpty) slot = (slot + 1) & mask_;
      slots_[slot] = s;
    }
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
  int shift_ = 64;
  std::vector<std::uint64_t> keys_;
};

// Points of a typical surface voxel: the voxel holding the median point. But when a third of
// the points sit in under 1 % of the voxels (a dense end face holds 20-35 % of a scan's points
// in a few hundred voxels), that voxel is the face's, the sparse ground far from the stations
// fell under a share of it, was dropped, and no longer filled its extent; then the voxel
// holding the 20th-percentile point stands for the surfaces. The uniform outliers, single
// points in many voxels, lie below it as long as they are under a fifth of the points.
double typicalCount(std::vector<std::uint32_t> counts, std::size_t points) {
  if (counts.empty()) return 0.0;
  std::sort(counts.begin(), counts.end());
  const auto several =
      static_cast<std::size_t>(counts.end() - std::lower_bound(counts.begin(), counts.end(), 2u));
  std::size_t top = 0, densest = 0;
  for (auto it = counts.rbegin(); it != counts.rend() && 3 * top < points; ++it, ++densest)
    top += *it;
  const std::size_t share = 100 * densest < several ? 5 : 2;
  std::size_t seen = 0;
  for (const auto c : counts) {
    seen += c;
    if (share * seen >= points) return c;
  }
  return counts.back();
}

struct VoxelRule {
  std::uint32_t min_points = 1;
  double min_typical_share = 0.0;
  bool record = true;
  int threads = 1;
};

// Groups the points by key(i) into voxels numbered in key order and fills `out` with
// their centroids and counts; voxels under the rule's counts are dropped (their points map
// to kNoVoxel). Memory beyond the cloud: 4 bytes a point (the point → voxel map) and the
// per-thread key tables, instead of sorting (key, index) pairs and a buffer of as many.
// Each centroid sums its points in index order, so the output does not depend on threads.
template <typename KeyOf>
void groupIntoVoxels(const Cloud& cloud, const KeyOf& key, const VoxelRule& rule,
                     VoxelResult& out) {
  const std::size_t n = cloud.size();
  const int chunks = threadsFor(n, kParallelMinCheap, rule.threads);
  std::vector<std::uint32_t> voxel = hugeVector<std::uint32_t>(n);
  std::vector<KeyTable> tables(static_cast<std::size_t>(chunks));
#pragma omp parallel for num_threads(chunks) schedule(static, 1)
  for (int c = 0; c < chunks; ++c) {
    KeyTable& table = tables[static_cast<std::size_t>(c)];
    const std::size_t begin = n * static_cast<std::size_t>(c) / static_cast<std::size_t>(chunks);
    const std::size_t end = n * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(chunks);
    // Keys computed kAhead points early, their slots prefetched meanwhile.
    constexpr std::size_t kAhead = 8;
    std::array<std::uint64_t, kAhead> ahead{};
    for (std::size_t i = begin; i < std::min(end, begin + kAhead); ++i) {
      ahead[(i - begin) % kAhead] = key(i);
      table.prefetch(ahead[(i - begin) % kAhead]);
    }
    for (std::size_t i = begin; i < end; ++i) {
      std::uint64_t& next = ahead[(i - begin) % kAhead];
      const std::uint64_t k = next;
      if (i + kAhead < end) {
        next = key(i + kAhead);
        table.prefetch(next);
      }
      voxel[i] = table.idOf(k);
    }
  }

  // Every key once, in key order; each table's ids renumbered into it.
  std::vector<std::uint64_t> keys;
  for (const auto& t : tables) keys.insert(keys.end(), t.keys().begin(), t.keys().end());
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<std::uint32_t> counts(keys.size(), 0);
  std::vector<std::vector<std::uint32_t>> global(tables.size());
  for (std::size_t c = 0; c < tables.size(); ++c) {
    const auto& t = tables[c];
    const std::vector<std::uint32_t> t_counts = t.counts();
    global[c].resize(t.keys().size());
    for (std::size_t id = 0; id < t.keys().size(); ++id) {
      const auto g = static_cast<std::uint32_t>(
          std::lower_bound(keys.begin(), keys.end(), t.keys()[id]) - keys.begin());
      global[c][id] = g;
      counts[g] += t_counts[id];
    }
  }
  tables.clear();
  tables.shrink_to_fit();

  std::uint32_t least = rule.min_points;
  if (rule.min_typical_share > 0.0)
    least = std::max(least, static_cast<std::uint32_t>(
                                std::ceil(rule.min_typical_share * typicalCount(counts, n))));
  std::vector<std::uint32_t> kept_id(keys.size(), kNoVoxel);
  std::uint32_t kept = 0;
  for (std::size_t g = 0; g < keys.size(); ++g) {
    if (counts[g] >= least) {
      out.counts.push_back(counts[g]);
      kept_id[g] = kept++;
    } else {
      out.dropped_points += counts[g];
    }
  }
  for (auto& ids : global)
    for (auto& id : ids) id = kept_id[id];
#pragma omp parallel for num_threads(chunks) schedule(static, 1)
  for (int c = 0; c < chunks; ++c) {
    const auto& ids = global[static_cast<std::size_t>(c)];
    const std::size_t begin = n * static_cast<std::size_t>(c) / static_cast<std::size_t>(chunks);
    const std::size_t end = n * static_cast<std::size_t>(c + 1) / static_cast<std::size_t>(chunks);
    for (std::size_t i = begin; i < end; ++i) voxel[i] = ids[voxel[i]];
  }

  // Each thread sums a range of voxels over all points, so every sum runs in index order.
  std::vector<Eigen::Vector3d> sums(kept, Eigen::Vector3d::Zero());
#pragma omp parallel for num_threads(chunks) schedule(static, 1)
  for (int c = 0; c < chunks; ++c) {
    const std::uint32_t lo = static_cast<std::uint32_t>(
        std::uint64_t{kept} * static_cast<std::uint64_t>(c) / static_cast<std::uint64_t>(chunks));
    const std::uint32_t hi =
        static_cast<std::uint32_t>(std::uint64_t{kept} * static_cast<std::uint64_t>(c + 1) /
                                   static_cast<std::uint64_t>(chunks));
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t v = voxel[i];
      if (v >= lo && v < hi) sums[v] += cloud.points[i].cast<double>();
    }
  }
  out.cloud.points.resize(kept);
  for (std::uint32_t v = 0; v < kept; ++v)
    out.cloud.points[v] = (sums[v] / static_cast<double>(out.counts[v])).cast<float>();
  if (rule.record) out.point_voxel = std::move(voxel);
}

// Spreads the low 21 bits of v to every third bit (Morton interleaving).
std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFULL;
  v = (v | v << 16) & 0x1F0000FF0000FFULL;
  v = (v | v << 8) & 0x100F00F00F00F00FULL;
  v = (v | v << 4) & 0x10C30C30C30C30C3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

void finish(const Cloud& cloud, const Stopwatch& clock, VoxelResult& out) {
  out.input_points = cloud.size();
  out.kept_fraction = static_cast<double>(out.cloud.size()) / static_cast<double>(cloud.size());
  if (out.cloud.size() == cloud.size())
    out.warnings.push_back("voxel filter kept every point: the leaf is finer than the spacing");
  out.elapsed_ms = clock.elapsedMs();
}

}  // namespace

VoxelResult voxelDownsample(const Cloud& cloud, const VoxelParams& params) {
  const Stopwatch clock;
  checkLeaf(params.leaf_mm, "leaf_mm");
  const int threads = std::max(1, params.threads);
  const auto [lo, hi] = checkedBounds(cloud, threads);
  const Grid grid(lo, hi, params.leaf_mm);

  VoxelResult out;
  out.cloud.origin_mm = cloud.origin_mm;
  const VoxelRule rule{.min_points = static_cast<std::uint32_t>(std::max(1, params.min_points)),
                       .min_typical_share = params.min_typical_share,
                       .record = params.record_point_voxel,
                       .threads = threads};
  groupIntoVoxels(
      cloud, [&](std::size_t i) { return grid.key(cloud.points[i]); }, rule, out);
  if (out.cloud.empty())
    throw Error(kStage,
                "no voxel holds min_points = " + std::to_string(params.min_points) + " points");
  finish(cloud, clock, out);
  return out;
}

VoxelResult adaptiveVoxelDownsample(const Cloud& cloud, const AdaptiveVoxelParams& params) {
  const Stopwatch clock;
  checkLeaf(params.coarse_leaf_mm, "coarse_leaf_mm");
  checkLeaf(params.fine_leaf_mm, "fine_leaf_mm");
  if (params.fine_leaf_mm > params.coarse_leaf_mm)
    throw Error(kStage, "fine_leaf_mm must not exceed coarse_leaf_mm");
  if (params.k_neighbours < 3) throw Error(kStage, "k_neighbours must be at least 3");
  const int threads = std::max(1, params.threads);

  // The coarse pass always records voxels: the fine pass needs each point's coarse voxel.
  const VoxelResult coarse = voxelDownsample(
      cloud, {.leaf_mm = params.coarse_leaf_mm, .record_point_voxel = true, .threads = threads});
  const auto nc = static_cast<std::ptrdiff_t>(coarse.cloud.size());
  std::vector<std::uint8_t> refine(coarse.cloud.size(), 0);
  {
    const KdTree tree(coarse.cloud);
    const auto k = static_cast<std::size_t>(params.k_neighbours);
    // A neighbourhood is local: farther centroids say nothing of this voxel's curvature.
    const auto bound = static_cast<float>(kNeighbourhoodLeaves * params.coarse_leaf_mm);
#pragma omp parallel num_threads(threads)
    {
      std::vector<std::uint32_t> idx(k);
      std::vector<float> d2(k);
#pragma omp for schedule(static)
      for (std::ptrdiff_t v = 0; v < nc; ++v) {
        const std::size_t found =
            tree.knnWithin(coarse.cloud.points[v], k, bound, idx.data(), d2.data());
        if (found < 3) continue;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t j = 0; j < found; ++j) mean += coarse.cloud.points[idx[j]].cast<double>();
        mean /= static_cast<double>(found);
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < found; ++j) {
          const Eigen::Vector3d d = coarse.cloud.points[idx[j]].cast<double>() - mean;
          cov += d * d.transpose();
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
        eig.computeDirect(cov, Eigen::EigenvaluesOnly);
        const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);
        const double total = lambda.sum();
        if (total > 0.0 && lambda(0) / total > params.curvature_threshold) refine[v] = 1;
      }
    }
  }

  // Flat voxels keep their coarse index as key; refined points take a fine key with the
  // top bit set, so they sort after every coarse voxel.
  const auto [lo, hi] = checkedBounds(cloud, threads);
  const Grid fine(lo, hi, params.fine_leaf_mm);
  constexpr std::uint64_t kFineBit = std::uint64_t{1} << 63;
  VoxelResult out;
  out.cloud.origin_mm = cloud.origin_mm;
  groupIntoVoxels(
      cloud,
      [&](std::size_t i) {
        const std::uint32_t v = coarse.point_voxel[i];
        return refine[v] ? kFineBit | fine.key(cloud.points[i]) : std::uint64_t{v};
      },
      {.record = params.record_point_voxel, .threads = threads}, out);
  out.refined_voxels = static_cast<std::size_t>(std::count(refine.begin(), refine.end(), 1));
  out.warnings = coarse.warnings;
  finish(cloud, clock, out);
  return out;
}

LeafChoice leafForVoxelBudget(const Cloud& cloud, const LeafBudgetParams& params) {
  checkLeaf(params.min_leaf_mm, "min_leaf_mm");
  if (cloud.empty()) throw Error(kStage, "empty cloud");
  if (params.max_voxels < 1 || params.sample_points < 2)
    throw Error(kStage, "max_voxels and sample_points must be positive");
  const std::size_t n = cloud.size();
  const std::size_t m = std::min(n, params.sample_points);
  Eigen::Vector3f lo = cloud.points[0];
  for (std::size_t s = 0; s < m; ++s) lo = lo.cwiseMin(cloud.points[s * n / m]);
  // 21 bits an axis: 42 km at a 20 mm leaf; farther points share the last cell.
  const double inv = 1.0 / params.min_leaf_mm;
  std::vector<std::uint64_t> codes(m);
  for (std::size_t s = 0; s < m; ++s) {
    const Eigen::Vector3f d = cloud.points[s * n / m] - lo;
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const double c = std::clamp(std::floor(static_cast<double>(d[a]) * inv), 0.0, 2097151.0);
      code |= spread3(static_cast<std::uint64_t>(c)) << a;
    }
    codes[s] = code;
  }
  std::sort(codes.begin(), codes.end());
  // At the leaves min_leaf_mm × 2^k the subsample's well-filled voxels stand for about a
  // leaf² of surface each; finer, the sparse parts are missed, so the largest such area is
  // taken. Voxels under min_typical_share of the typical count (and single points) are the
  // outliers', which fill more voxels the coarser the leaf.
  LeafChoice out{params.min_leaf_mm, 0.0};
  std::vector<std::size_t> runs;
  for (int k = 0; k <= kAreaLevels; ++k) {
    const int shift = 3 * k;
    runs.clear();
    for (std::size_t i = 0, end = 0; i < m; i = end) {
      while (end < m && (codes[end] >> shift) == (codes[i] >> shift)) ++end;
      runs.push_back(end - i);
    }
    std::vector<std::size_t> sorted = runs;
    std::sort(sorted.begin(), sorted.end());
    std::size_t seen = 0, typical = 0;
    for (const auto r : sorted) {
      seen += r;
      typical = r;
      if (2 * seen >= m) break;
    }
    const auto least =
        std::max<std::size_t>(2, static_cast<std::size_t>(std::ceil(params.min_typical_share *
                                                                    static_cast<double>(typical))));
    const auto voxels = static_cast<double>(
        std::count_if(runs.begin(), runs.end(), [&](std::size_t r) { return r >= least; }));
    const double leaf = params.min_leaf_mm * std::exp2(k);
    out.surface_area_mm2 = std::max(out.surface_area_mm2, voxels * leaf * leaf);
  }
  if (n > params.max_voxels)
    out.leaf_mm = std::max(params.min_leaf_mm, std::sqrt(out.surface_area_mm2 /
                                                         static_cast<double>(params.max_voxels)));
  return out;
}

namespace {

std::vector<std::uint8_t> keptVoxelMask(const VoxelResult& result,
                                        std::span<const std::uint32_t> kept_voxels) {
  if (result.point_voxel.size() != result.input_points)
    throw Error(kStage, "point voxels were not recorded (record_point_voxel = false)");
  std::vector<std::uint8_t> keep(result.cloud.size(), 0);
  for (const auto v : kept_voxels) {
    if (v >= keep.size()) throw Error(kStage, "voxel index out of range");
    keep[v] = 1;
  }
  return keep;
}

}  // namespace

std::vector<std::uint32_t> expandToInput(const VoxelResult& result,
                                         std::span<const std::uint32_t> kept_voxels, int threads) {
  const std::vector<std::uint8_t> keep = keptVoxelMask(result, kept_voxels);
  // Two passes (count, then fill) over per-thread chunks keep the output ascending.
  const std::size_t n = result.point_voxel.size();
  const int nt = threadsFor(n, kParallelMinCheap, threads);
  std::vector<std::size_t> offsets(static_cast<std::size_t>(nt) + 1, 0);
  std::vector<std::uint32_t> out;
#pragma omp parallel num_threads(nt)
  {
    const auto tn = static_cast<std::size_t>(omp_get_num_threads());
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t begin = n * t / tn, end = n * (t + 1) / tn;
    std::size_t count = 0;
    for (std::size_t i = begin; i < end; ++i)
      count += result.point_voxel[i] != kNoVoxel && keep[result.point_voxel[i]];
    offsets[t + 1] = count;
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t tt = 0; tt < tn; ++tt) offsets[tt + 1] += offsets[tt];
      out.resize(offsets[tn]);
    }
    std::size_t at = offsets[t];
    for (std::size_t i = begin; i < end; ++i)
      if (result.point_voxel[i] != kNoVoxel && keep[result.point_voxel[i]])
        out[at++] = static_cast<std::uint32_t>(i);
  }
  return out;
}

void keepInputPoints(const VoxelResult& result, std::span<const std::uint32_t> kept_voxels,
                     Cloud& cloud) {
  const std::vector<std::uint8_t> keep = keptVoxelMask(result, kept_voxels);
  if (cloud.size() != result.input_points)
    throw Error(kStage, "the cloud has " + std::to_string(cloud.size()) +
                            " points, the voxel result was made from " +
                            std::to_string(result.input_points));
  const bool stations = !cloud.station.empty();
  std::size_t at = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::uint32_t v = result.point_voxel[i];
    if (v == kNoVoxel || !keep[v]) continue;
    cloud.points[at] = cloud.points[i];
    if (stations) cloud.station[at] = cloud.station[i];
    ++at;
  }
  cloud.points.resize(at);
  if (stations) cloud.station.resize(at);
  releaseSpareCapacity(cloud);
}

}  // namespace towerscan::engine
