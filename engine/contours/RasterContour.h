#pragma once
/// Raster contours of an end face (the gradient-contour paper, §2.2): the face's points
/// drawn into an occupancy image, smoothed, differentiated and thinned to edge points.

#include "engine/contours/Contour.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace towerscan::engine {

struct RasterContourParams {
  /// Pixel size, mm; 0 picks pixel_per_spacing × the estimated point spacing.
  double pixel_mm = 0.0;
  /// Pixel size in point spacings when pixel_mm is 0: large enough that the face's
  /// pixels are nearly all occupied, small enough to keep walls several pixels wide.
  double pixel_per_spacing = 1.5;
  /// Morphological closing radius, pixels, filling pixels the sampling missed; 0: none.
  int close_px = 1;
  /// Gaussian smoothing σ, pixels (eqs. 11–12).
  double sigma_px = 1.0;
  /// Edge threshold as a share of the gradient peak of an ideal straight edge.
  double min_gradient_ratio = 0.3;
  /// Ring simplification tolerance (Douglas–Peucker), pixels.
  double ring_tolerance_px = 1.0;
  /// Rings enclosing less than this many pixels are dropped as sampling noise.
  double min_ring_area_px = 4.0;
  /// Refuse images larger than this many pixels (pixel_mm too small for the face).
  std::size_t max_image_px = 64'000'000;
};

/// The raster contour: boundary points are sub-pixel edge points (quadratic peak fit
/// across the edge), rings the traced outlines of the occupancy mask. Throws
/// Error("contours", …) on fewer than 3 points, a face without area or an oversized image.
/// Reentrant: each thread keeps its own image buffers between calls.
[[nodiscard]] ContourResult rasterContour(const std::vector<Eigen::Vector2d>& plan_points_mm,
                                          const RasterContourParams& params);

/// The face's point spacing, mm, estimated from how many cells of a grid the points
/// occupy (a Poisson model of the sampling); needs no neighbour search.
[[nodiscard]] double estimateSpacing(const std::vector<Eigen::Vector2d>& plan_points_mm);

}  // namespace towerscan::engine
