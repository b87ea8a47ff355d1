#pragma once
/// Whether a scan's size can be a tower segment in the units its numbers were read in.

#include "engine/io/Units.h"

#include <Eigen/Core>

#include <optional>
#include <string>

namespace towerscan::engine {

/// The largest bounding-box side a tower-segment scan can have, mm. A segment is about
/// 12.6 x 8.4 x 6 m, and a station sees at most a few hundred metres of site; the smallest
/// useful scan is a piece of one end face, a few hundred mm. A metre file of anything under
/// 200 m read as mm falls below the lower bound, and a mm file of anything over 1 m read as
/// metres above the upper one.
inline constexpr double kSmallestScanMm = 200.0;
inline constexpr double kLargestScanMm = 1.0e6;

struct UnitsDoubt {
  /// Names the size found, the bounds and, when there is one, the likely units.
  std::string message;
  /// The units in which the scan would be a plausible size, if any.
  std::optional<Units> likely;
};

/// nullopt when the largest side of `extent_mm` (read in `units`) lies in
/// [kSmallestScanMm, kLargestScanMm]; else why not. Callers add the fix their users type.
[[nodiscard]] std::optional<UnitsDoubt> doubtUnits(const Eigen::Vector3d& extent_mm, Units units);

/// "mm" or "m".
[[nodiscard]] const char* unitsName(Units units);

}  // namespace towerscan::engine
