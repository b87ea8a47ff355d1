#pragma once
/// The alpha-shape paper's extremum corners (eqs. 15–18), corrected so that each
/// corner has its own formula.

#include "engine/corners/CornerTypes.h"

namespace towerscan::engine {

struct ExtremumParams {
  /// Weight of y against x in each corner's score (the paper's γ = 0.01). 0 uses the
  /// section's aspect length/width, which makes each score normal to a diagonal.
  double gamma = 0.0;
  /// Boundary points whose score is within this of the best (measured along the score
  /// direction) are candidates too; their spread is the corner's uncertainty, mm.
  double score_window_mm = 2.0;
};

/// Corner c = argmax over the outer boundary of sx·x + sy·γ·y, (sx, sy) = (±1, ±1) per
/// corner. Needs only `outer_boundary_mm`, `frame` and `plane`. Throws Error("corners")
/// on fewer than four boundary points. Thread-safe (pure function).
[[nodiscard]] CornerResult extremumCorners(const CornerInput& input, const ExtremumParams& params);

}  // namespace towerscan::engine
