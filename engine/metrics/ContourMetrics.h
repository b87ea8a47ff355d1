#pragma once
/// How close an extracted contour is to a reference outline (the alpha-shape paper,
/// §3.3: C_comp, D_H and C_SI), for benchmarks against synthetic truth.

#include "engine/contours/Contour.h"
#include "engine/core/Geometry.h"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace towerscan::engine {

struct ContourMetricsParams {
  /// Tolerance ε of C_comp and the overlap threshold of C_SI, mm.
  double epsilon_mm = 1.0;
  /// Reference rings are sampled at this step for the reference-to-extracted
  /// distances and C_comp, mm.
  double reference_step_mm = 0.5;
};

struct ContourMetrics {
  /// C_comp (eq. 20): share of reference samples within ε of the extracted points, %.
  double completeness_pct = 0.0;
  /// Largest distance from an extracted point to the reference, mm.
  double hausdorff_extracted_to_reference_mm = 0.0;
  /// Largest distance from a reference sample to the extracted points, mm.
  double hausdorff_reference_to_extracted_mm = 0.0;
  /// D_H (eq. 21): the larger of the two directed distances, mm.
  double hausdorff_mm = 0.0;
  /// The larger of the two directions' 95th-percentile distances, mm.
  double hausdorff_p95_mm = 0.0;
  /// Each direction's 95th percentile: how far the extraction strays (extracted points from
  /// the reference) and how well it covers (reference samples from the extracted points), mm.
  double p95_extracted_to_reference_mm = 0.0;
  double p95_reference_to_extracted_mm = 0.0;
  /// Overlap ratio R of eq. 23: share of both sets within ε of the other, in [0, 1].
  double overlap_ratio = 0.0;
  /// D of eq. 23: mean of the two directions' mean distances, mm.
  double mean_distance_mm = 0.0;
  /// C_SI = R / (1 + D), D in mm; 1 for identical contours.
  double similarity = 0.0;
  /// Perimeter of the extracted and the reference outer rings, mm.
  double contour_length_mm = 0.0;
  double reference_length_mm = 0.0;
  std::size_t extracted_points = 0;
  std::size_t reference_samples = 0;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Compares an extracted contour's boundary points with reference rings (exact
/// point-to-segment distances one way, dense samples of the rings the other).
/// contour_length_mm is the extracted outer_length_mm. Throws Error("metrics", …) when
/// either side is empty. Reentrant.
[[nodiscard]] ContourMetrics compareContours(const ContourResult& extracted,
                                             const std::vector<Ring>& reference,
                                             const ContourMetricsParams& params);

/// Compares two point sets (both directions by nearest point); lengths stay 0.
[[nodiscard]] ContourMetrics comparePointSets(const std::vector<Eigen::Vector2d>& extracted_mm,
                                              const std::vector<Eigen::Vector2d>& reference_mm,
                                              const ContourMetricsParams& params);

/// Points along each ring's edges at most step_mm apart, starting at every vertex.
[[nodiscard]] std::vector<Eigen::Vector2d> sampleRings(const std::vector<Ring>& rings,
                                                       double step_mm);

}  // namespace towerscan::engine
