// Assembly check, after Sec. 3.2.2, eq. (19), of the alpha-shape paper: corner-by-corner
// Euclidean errors between segment N's upper face and segment N+1's lower face. Eq. (19)
// as printed subtracts squared coordinates; the intent, the Euclidean norm of the
// difference, is used here, in 3-D. Added (neither paper does it): the residuals after
// the best rigid motion of N+1's corners onto N's (Umeyama without scale), so a
// misplaced segment (large errors, small residuals) is told from a misfabricated one.
#include "engine/assembly/AssemblyCheck.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace towerscan::engine {
namespace {

void checkSize(const char* what, double upper_mm, double lower_mm, double max_ratio) {
  if (!(upper_mm > 0.0) || !(lower_mm > 0.0)) {
    throw Error("assembly", std::string("a face has no ") + what);
  }
  const double ratio = std::max(upper_mm, lower_mm) / std::min(upper_mm, lower_mm);
  if (ratio > max_ratio) {
    throw Error("assembly", std::string("the faces cannot be the same section: ") + what + " " +
                                std::to_string(upper_mm) + " mm against " +
                                std::to_string(lower_mm) + " mm (ratio " + std::to_string(ratio) +
                                " > " + std::to_string(max_ratio) + ")");
  }
}

}  // namespace

AssemblyReport checkAssembly(const FaceAnalysis& upper_of_n, const FaceAnalysis& lower_of_next,
                             const AssemblyParams& params) {
  const Stopwatch watch;
  if (!(params.tolerance_mm >= 0.0) || !(params.max_size_ratio >= 1.0)) {
    throw Error("assembly", "tolerance_mm must be >= 0 and max_size_ratio >= 1");
  }
  checkSize("length", upper_of_n.length_mm, lower_of_next.length_mm, params.max_size_ratio);
  checkSize("width", upper_of_n.width_mm, lower_of_next.width_mm, params.max_size_ratio);

  AssemblyReport report;
  report.tolerance_mm = params.tolerance_mm;
  // Work relative to N's first corner: scan coordinates can be 1e6–1e7 mm.
  const Eigen::Vector3d ref = upper_of_n.corners[0].position_mm;
  Eigen::Matrix<double, 3, 4> upper;
  Eigen::Matrix<double, 3, 4> lower;
  for (const CornerName name : kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    const auto col = static_cast<Eigen::Index>(c);
    upper.col(col) = upper_of_n.corners[c].position_mm - ref;
    lower.col(col) = lower_of_next.corners[c].position_mm - ref;
    CornerPair& pair = report.pairs[c];
    pair.corner = name;
    pair.delta_mm = lower.col(col) - upper.col(col);
    pair.error_mm = pair.delta_mm.norm();
  }
  const auto by_error = [](const CornerPair& a, const CornerPair& b) {
    return a.error_mm < b.error_mm;
  };
  report.max_error_mm =
      std::max_element(report.pairs.begin(), report.pairs.end(), by_error)->error_mm;
  report.min_error_mm =
      std::min_element(report.pairs.begin(), report.pairs.end(), by_error)->error_mm;
  report.within_tolerance = report.max_error_mm <= params.tolerance_mm;

  if (upper_of_n.frame.x_axis.dot(lower_of_next.frame.x_axis) < 0.0) {
    report.warnings.push_back(
        "assembly: the two faces' x axes point opposite ways; corner names may not correspond");
  }

  const Eigen::Matrix4d motion = Eigen::umeyama(lower, upper, false);
  const Eigen::Matrix3d rotation = motion.topLeftCorner<3, 3>();
  double sum2 = 0.0;
  for (Eigen::Index c = 0; c < 4; ++c) {
    const Eigen::Vector3d moved = rotation * lower.col(c) + motion.block<3, 1>(0, 3);
    const double r = (moved - upper.col(c)).norm();
    report.best_fit.residuals_mm[static_cast<std::size_t>(c)] = r;
    sum2 += r * r;
  }
  report.best_fit.rms_mm = std::sqrt(sum2 / 4.0);
  report.best_fit.rotation_deg = Eigen::AngleAxisd(rotation).angle() * 180.0 / std::numbers::pi;
  // The motion of the centroid: independent of where the scan frame's origin lies.
  report.best_fit.translation_mm = upper.rowwise().mean() - lower.rowwise().mean();
  report.elapsed_ms = watch.elapsedMs();
  return report;
}

}  // namespace towerscan::engine
