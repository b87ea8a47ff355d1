// The extremum corner method of Sec. 3.2.1, eqs. (15)–(18), of "Improved alpha-shape
// feature extraction for steel bridge-tower sections".
//
// The paper writes p_TL = p_BL = argmin(x − γy) and p_TR = p_BR = argmax(x + γy): two
// corners share one formula, so they are the same point. Even with the signs fixed, γ =
// 0.01 makes each score almost pure x, so a face turned by more than atan(γ) ≈ 0.6° in
// its frame puts both left (or right) corners on one point. Here each corner has its
// own direction d_c = (sx, sy·γ) with sx, sy = ±1, and γ defaults to length/width so
// d_c is normal to the section's diagonal: each corner stays the extremum for any
// rectangle turned by less than about ±(90° − 2·atan(width/length))/2 in plan.
#include "engine/corners/ExtremumCorners.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace towerscan::engine {
namespace {

/// (sx, sy) per CornerName: bottom_left, bottom_right, top_right, top_left.
constexpr std::array<std::array<double, 2>, 4> kSigns = {
    {{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}};

}  // namespace

CornerResult extremumCorners(const CornerInput& input, const ExtremumParams& params) {
  const Stopwatch watch;
  const auto& points = input.outer_boundary_mm;
  if (points.size() < 4) {
    throw Error("corners", "face does not have four sides: only " + std::to_string(points.size()) +
                               " outer boundary points");
  }
  if (params.gamma < 0.0 || params.score_window_mm < 0.0) {
    throw Error("corners", "gamma and score_window_mm must not be negative");
  }
  Eigen::Vector2d lo = points.front();
  Eigen::Vector2d hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d extent = hi - lo;
  if (extent.minCoeff() <= 0.0) {
    throw Error("corners", "face does not have four sides: the outer boundary is degenerate");
  }
  const double gamma = params.gamma > 0.0 ? params.gamma : extent.x() / extent.y();

  CornerResult result;
  result.method = params.gamma > 0.0 ? "extremum(gamma=" + std::to_string(params.gamma) + ")"
                                     : "extremum(diagonal)";
  for (const CornerName name : kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    const Eigen::Vector2d d = Eigen::Vector2d(kSigns[c][0], kSigns[c][1] * gamma).normalized();
    double best = -std::numeric_limits<double>::infinity();
    std::size_t best_i = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double s = d.dot(points[i]);
      if (s > best) {
        best = s;
        best_i = i;
      }
    }
    // A flat score near the maximum (a chamfer or rounding facing d) leaves the corner
    // anywhere along it: report that spread as the uncertainty.
    double spread = 0.0;
    std::size_t support = 0;
    for (const auto& p : points) {
      if (d.dot(p) >= best - params.score_window_mm) {
        spread = std::max(spread, (p - points[best_i]).norm());
        ++support;
      }
    }
    Corner& corner = result.corners[c];
    corner.plan_mm = points[best_i];
    corner.position_mm = liftToPlane(input.frame, input.plane, corner.plan_mm);
    corner.uncertainty_mm = spread;
    result.side_support[c] = support;
  }
  for (std::size_t a = 0; a < 4; ++a) {
    for (std::size_t b = a + 1; b < 4; ++b) {
      if ((result.corners[a].plan_mm - result.corners[b].plan_mm).norm() <
          1e-3 * extent.minCoeff()) {
        throw Error("corners", "face does not have four sides: corners " +
                                   std::string(cornerLabel(kCornerNames[a])) + " and " +
                                   std::string(cornerLabel(kCornerNames[b])) + " coincide");
      }
    }
  }
  result.points_used = points.size();
  result.elapsed_ms = watch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
