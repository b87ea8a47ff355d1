#include "engine/io/UnitsCheck.h"

#include <cstdio>

namespace towerscan::engine {
namespace {

/// A length given in mm, in the unit that reads best: "25.6 mm", "12.6 m", "12.6 km".
std::string readable(double mm) {
  char text[48];
  if (mm >= 1.0e6) {
    std::snprintf(text, sizeof text, "%.3g km", mm / 1.0e6);
  } else if (mm >= 1.0e3) {
    std::snprintf(text, sizeof text, "%.3g m", mm / 1.0e3);
  } else {
    std::snprintf(text, sizeof text, "%.3g mm", mm);
  }
  return text;
}

bool plausible(double largest_mm) {
  return largest_mm >= kSmallestScanMm && largest_mm <= kLargestScanMm;
}

}  // namespace

const char* unitsName(Units units) {
  return units == Units::Metres ? "m" : "mm";
}

std::optional<UnitsDoubt> doubtUnits(const Eigen::Vector3d& extent_mm, Units units) {
  const double largest = extent_mm.maxCoeff();
  if (plausible(largest)) return std::nullopt;
  const Units other = units == Units::Metres ? Units::Millimetres : Units::Metres;
  const double as_other = largest * unitScaleMm(other) / unitScaleMm(units);
  UnitsDoubt doubt;
  doubt.message = std::string("read as ") + (units == Units::Metres ? "metres" : "millimetres") +
                  ", the scan is " + readable(largest) + " across at most, " +
                  (largest < kSmallestScanMm ? "too small" : "too large") +
                  " for a tower segment (" + readable(kSmallestScanMm) + " to " +
                  readable(kLargestScanMm) + ")";
  if (plausible(as_other)) {
    doubt.likely = other;
    doubt.message += std::string(": its numbers look like ") +
                     (other == Units::Metres ? "metres" : "millimetres") + " (" +
                     readable(as_other) + ")";
  } else {
    doubt.message += " in either unit";
  }
  return doubt;
}

}  // namespace towerscan::engine
