#pragma once
/// Statistical and radius outlier removal: optional filters beside the paper's
/// density-adaptive clustering (Denoise.h).

#include "engine/core/Cloud.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace towerscan::engine {

struct StatisticalOutlierParams {
  /// Neighbours (the point itself excluded) whose mean distance scores a point.
  int k_neighbours = 16;
  /// A point is an outlier when its mean distance exceeds μ + std_multiplier·σ of all
  /// points' mean distances.
  double std_multiplier = 1.0;
  /// Threads for the neighbour queries.
  int threads = 1;
};

struct RadiusOutlierParams {
  /// Search radius, mm.
  double radius_mm = 10.0;
  /// A point with fewer other points within radius_mm is an outlier.
  int min_neighbours = 4;
  /// Threads for the neighbour queries.
  int threads = 1;
};

struct OutlierResult {
  /// Indices of the kept points into the input, ascending (selectPoints makes the cloud).
  std::vector<std::uint32_t> kept;
  std::size_t input_points = 0;
  double removed_fraction = 0.0;
  /// Statistical filter only: the mean-distance threshold μ + m·σ, mm.
  double threshold_mm = 0.0;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// PCL-style statistical outlier removal. Throws Error("preprocess.sor") on an empty
/// cloud or k_neighbours < 1; a cloud of at most k points is kept whole, with a warning.
[[nodiscard]] OutlierResult statisticalOutlierRemoval(const Cloud& cloud,
                                                      const StatisticalOutlierParams& params);

/// Radius outlier removal. Throws Error("preprocess.ror") on an empty cloud, a
/// non-positive radius or a negative min_neighbours.
[[nodiscard]] OutlierResult radiusOutlierRemoval(const Cloud& cloud,
                                                 const RadiusOutlierParams& params);

}  // namespace towerscan::engine
