// Statistical outlier removal (Rusu et al., 2008, as in PCL) and radius outlier removal.
#include "engine/preprocess/OutlierRemoval.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/preprocess/RadixSort.h"
#include "engine/spatial/KdTree.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace towerscan::engine {
namespace {

std::vector<std::uint32_t> indicesWhere(const std::vector<std::uint8_t>& keep) {
  std::vector<std::uint32_t> kept;
  kept.reserve(keep.size());
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) kept.push_back(static_cast<std::uint32_t>(i));
  return kept;
}

void finish(const Cloud& cloud, const Stopwatch& clock, OutlierResult& out) {
  out.input_points = cloud.size();
  out.removed_fraction =
      1.0 - static_cast<double>(out.kept.size()) / static_cast<double>(cloud.size());
  out.elapsed_ms = clock.elapsedMs();
}

// Mean spacing of a typical cloud is unknown here; a 10 mm cell keeps queries local.
constexpr double kOrderCellMm = 10.0;

}  // namespace

OutlierResult statisticalOutlierRemoval(const Cloud& cloud,
                                        const StatisticalOutlierParams& params) {
  const Stopwatch clock;
  if (cloud.empty()) throw Error("preprocess.sor", "empty cloud");
  if (params.k_neighbours < 1) throw Error("preprocess.sor", "k_neighbours must be at least 1");
  OutlierResult out;
  const auto k = static_cast<std::size_t>(params.k_neighbours);
  if (cloud.size() <= k) {
    out.kept.resize(cloud.size());
    std::iota(out.kept.begin(), out.kept.end(), 0u);
    out.warnings.push_back("statistical filter skipped: no more points than k_neighbours");
    finish(cloud, clock, out);
    return out;
  }
  const int threads = std::max(1, params.threads);
  const KdTree tree(cloud);
  const std::vector<std::uint32_t> order = spatialOrder(cloud.points, kOrderCellMm, threads);
  std::vector<double> mean_distance(cloud.size());
  const auto n = static_cast<std::ptrdiff_t>(cloud.size());
#pragma omp parallel num_threads(threads)
  {
    std::vector<std::uint32_t> idx(k + 1);
    std::vector<float> d2(k + 1);
#pragma omp for schedule(static)
    for (std::ptrdiff_t o = 0; o < n; ++o) {
      const std::uint32_t i = order[o];
      const std::size_t found = tree.knn(cloud.points[i], k + 1, idx.data(), d2.data());
      // Skip the point itself (or one exact duplicate, which is as good).
      double sum = 0.0;
      for (std::size_t j = 1; j < found; ++j) sum += std::sqrt(static_cast<double>(d2[j]));
      mean_distance[i] = sum / static_cast<double>(found - 1);
    }
  }
  const double mu = std::accumulate(mean_distance.begin(), mean_distance.end(), 0.0) /
                    static_cast<double>(cloud.size());
  double var = 0.0;
  for (const double d : mean_distance) var += (d - mu) * (d - mu);
  const double sigma = std::sqrt(var / static_cast<double>(cloud.size() - 1));
  out.threshold_mm = mu + params.std_multiplier * sigma;
  std::vector<std::uint8_t> keep(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) keep[i] = mean_distance[i] <= out.threshold_mm;
  out.kept = indicesWhere(keep);
  finish(cloud, clock, out);
  return out;
}

OutlierResult radiusOutlierRemoval(const Cloud& cloud, const RadiusOutlierParams& params) {
  const Stopwatch clock;
  if (cloud.empty()) throw Error("preprocess.ror", "empty cloud");
  if (!(params.radius_mm > 0.0)) throw Error("preprocess.ror", "radius_mm must be positive");
  if (params.min_neighbours < 0) throw Error("preprocess.ror", "min_neighbours is negative");
  const int threads = std::max(1, params.threads);
  const KdTree tree(cloud);
  const std::vector<std::uint32_t> order =
      spatialOrder(cloud.points, std::max(params.radius_mm, 1.0), threads);
  // The point itself is within the radius too, hence the + 1.
  const auto need = static_cast<std::size_t>(params.min_neighbours) + 1;
  const auto r = static_cast<float>(params.radius_mm);
  std::vector<std::uint8_t> keep(cloud.size());
  const auto n = static_cast<std::ptrdiff_t>(cloud.size());
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::ptrdiff_t o = 0; o < n; ++o) {
    const std::uint32_t i = order[o];
    keep[i] = tree.countWithin(cloud.points[i], r, need) >= need;
  }
  OutlierResult out;
  out.kept = indicesWhere(keep);
  if (out.kept.empty()) out.warnings.push_back("radius filter removed every point");
  finish(cloud, clock, out);
  return out;
}

}  // namespace towerscan::engine
