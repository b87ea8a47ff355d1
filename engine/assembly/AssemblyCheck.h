#pragma once
/// Corner-by-corner assembly errors between segment N's upper face and
/// segment N+1's lower face, and the best-fit rigid alignment of the two.

#include "engine/core/Geometry.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace towerscan::engine {

struct AssemblyParams {
  /// A pair passes when every corner error is at most this, mm.
  double tolerance_mm = 10.0;
  /// Refuse faces whose length or width differ by more than this factor.
  double max_size_ratio = 1.2;
};

struct CornerPair {
  CornerName corner = CornerName::BottomLeft;
  /// lower-face corner minus upper-face corner, scan frame, mm.
  Eigen::Vector3d delta_mm = Eigen::Vector3d::Zero();
  double error_mm = 0.0;  ///< |delta_mm|
};

/// What is left after the best rigid motion of N+1's outline onto N's: separates a
/// misplaced segment (large errors, small residuals) from a misfabricated one.
struct BestFit {
  std::array<double, 4> residuals_mm{};  ///< per corner, indexed by CornerName
  double rotation_deg = 0.0;
  /// Shift of the corners' centroid (N+1 onto N), scan frame.
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  double rms_mm = 0.0;
};

struct AssemblyReport {
  std::array<CornerPair, 4> pairs{};  ///< indexed by CornerName
  double max_error_mm = 0.0;
  double min_error_mm = 0.0;
  double tolerance_mm = 0.0;
  bool within_tolerance = false;
  BestFit best_fit;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Throws Error("assembly", …) when the two faces cannot be the same section.
[[nodiscard]] AssemblyReport checkAssembly(const FaceAnalysis& upper_of_n,
                                           const FaceAnalysis& lower_of_next,
                                           const AssemblyParams& params);

}  // namespace towerscan::engine
