// Contour metrics of the alpha-shape paper (improved-alpha-shape-tower-sections), §3.3:
// completeness C_comp (eq. 20), Hausdorff distance D_H (eq. 21) and the similarity
// index C_SI (eq. 23).
//
// Eq. 20 averages over "the original points P"; measured against a reference outline,
// P is read as the reference outline's samples, so C_comp is the share of the true
// outline that the extraction covers within ε. Eq. 23 is garbled in print (a sum where
// the text defines a ratio); this implements the stated intent C_SI = R / (1 + D), with
// the overlap R counted within ε and D the mean of the two mean nearest distances.

#include "engine/metrics/ContourMetrics.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/spatial/KdTree.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "metrics";

struct Segment {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
  [[nodiscard]] double distance(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d ab = b - a;
    const double length_sq = ab.squaredNorm();
    const double t = length_sq > 0.0 ? std::clamp((p - a).dot(ab) / length_sq, 0.0, 1.0) : 0.0;
    return (a + t * ab - p).norm();
  }
};

/// Samples of the rings, each remembering the segment it lies on.
struct SampledRings {
  std::vector<Eigen::Vector2d> points;
  std::vector<std::uint32_t> segment_of;
  std::vector<Segment> segments;
};

SampledRings sample(const std::vector<Ring>& rings, double step_mm) {
  if (!(step_mm > 0.0)) throw Error(kStage, "the sampling step must be positive");
  SampledRings out;
  for (const Ring& ring : rings) {
    const auto& v = ring.vertices_mm;
    for (std::size_t i = 0, n = v.size(); i < n; ++i) {
      const Segment segment{v[i], v[(i + 1) % n]};
      const double length = (segment.b - segment.a).norm();
      const auto pieces = static_cast<std::size_t>(std::max(1.0, std::ceil(length / step_mm)));
      const auto id = static_cast<std::uint32_t>(out.segments.size());
      for (std::size_t k = 0; k < pieces; ++k) {
        const double t = static_cast<double>(k) / static_cast<double>(pieces);
        out.points.push_back(segment.a + t * (segment.b - segment.a));
        out.segment_of.push_back(id);
      }
      out.segments.push_back(segment);
    }
  }
  return out;
}

std::vector<double> nearestDistances(const std::vector<Eigen::Vector2d>& queries,
                                     const std::vector<Eigen::Vector2d>& targets) {
  const KdTree2d tree(targets);
  return engine::nearestDistances(tree, queries);
}

/// Exact distances to the rings' segments: the nearest segment's closest point lies
/// within half a step of a sample, so only segments of samples within d + step count.
std::vector<double> segmentDistances(const std::vector<Eigen::Vector2d>& queries,
                                     const SampledRings& rings, double step_mm) {
  const KdTree2d tree(rings.points);
  std::vector<double> distances(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const KdTree2d::Nearest nearest = tree.nearest(queries[i]);
    double best = rings.segments[rings.segment_of[nearest.index]].distance(queries[i]);
    for (const std::uint32_t sample :
         tree.radius(queries[i], nearest.distance_mm + step_mm).indices)
      best = std::min(best, rings.segments[rings.segment_of[sample]].distance(queries[i]));
    distances[i] = best;
  }
  return distances;
}

double percentile95(std::vector<double> values) {
  const auto rank =
      static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(values.size()))) - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank),
                   values.end());
  return values[rank];
}

double mean(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

ContourMetrics fromDistances(const std::vector<double>& extracted_to_reference,
                             const std::vector<double>& reference_to_extracted, double epsilon_mm) {
  ContourMetrics m;
  const auto within = [&](const std::vector<double>& d) {
    return static_cast<double>(
        std::count_if(d.begin(), d.end(), [&](double x) { return x <= epsilon_mm; }));
  };
  const double covered = within(reference_to_extracted);
  m.completeness_pct = 100.0 * covered / static_cast<double>(reference_to_extracted.size());
  m.hausdorff_extracted_to_reference_mm =
      *std::max_element(extracted_to_reference.begin(), extracted_to_reference.end());
  m.hausdorff_reference_to_extracted_mm =
      *std::max_element(reference_to_extracted.begin(), reference_to_extracted.end());
  m.hausdorff_mm =
      std::max(m.hausdorff_extracted_to_reference_mm, m.hausdorff_reference_to_extracted_mm);
  m.p95_extracted_to_reference_mm = percentile95(extracted_to_reference);
  m.p95_reference_to_extracted_mm = percentile95(reference_to_extracted);
  m.hausdorff_p95_mm = std::max(m.p95_extracted_to_reference_mm, m.p95_reference_to_extracted_mm);
  m.overlap_ratio =
      (within(extracted_to_reference) + covered) /
      static_cast<double>(extracted_to_reference.size() + reference_to_extracted.size());
  m.mean_distance_mm = 0.5 * (mean(extracted_to_reference) + mean(reference_to_extracted));
  m.similarity = m.overlap_ratio / (1.0 + m.mean_distance_mm);
  m.extracted_points = extracted_to_reference.size();
  m.reference_samples = reference_to_extracted.size();
  return m;
}

void checkParams(const ContourMetricsParams& params) {
  if (!(params.epsilon_mm >= 0.0) || !(params.reference_step_mm > 0.0)) {
    throw Error(kStage, "epsilon must be non-negative and the reference step positive");
  }
}

}  // namespace

std::vector<Eigen::Vector2d> sampleRings(const std::vector<Ring>& rings, double step_mm) {
  return sample(rings, step_mm).points;
}

ContourMetrics compareContours(const ContourResult& extracted, const std::vector<Ring>& reference,
                               const ContourMetricsParams& params) {
  const Stopwatch watch;
  checkParams(params);
  if (extracted.boundary_points_mm.empty()) throw Error(kStage, "the contour has no points");
  const SampledRings samples = sample(reference, params.reference_step_mm);
  if (samples.points.empty()) throw Error(kStage, "the reference outline is empty");

  ContourMetrics m = fromDistances(
      segmentDistances(extracted.boundary_points_mm, samples, params.reference_step_mm),
      nearestDistances(samples.points, extracted.boundary_points_mm), params.epsilon_mm);
  m.contour_length_mm = extracted.outer_length_mm;
  const Ring* largest = nullptr;
  for (const Ring& ring : reference) {
    if (ring.is_outer &&
        (largest == nullptr || std::abs(signedArea(ring)) > std::abs(signedArea(*largest)))) {
      largest = &ring;
    }
  }
  m.reference_length_mm = largest != nullptr ? perimeter(*largest) : 0.0;
  m.elapsed_ms = watch.elapsedMs();
  return m;
}

ContourMetrics comparePointSets(const std::vector<Eigen::Vector2d>& extracted_mm,
                                const std::vector<Eigen::Vector2d>& reference_mm,
                                const ContourMetricsParams& params) {
  const Stopwatch watch;
  checkParams(params);
  if (extracted_mm.empty() || reference_mm.empty()) throw Error(kStage, "a point set is empty");
  ContourMetrics m = fromDistances(nearestDistances(extracted_mm, reference_mm),
                                   nearestDistances(reference_mm, extracted_mm), params.epsilon_mm);
  m.elapsed_ms = watch.elapsedMs();
  return m;
}

}  // namespace towerscan::engine
