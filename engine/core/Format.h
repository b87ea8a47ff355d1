#pragma once
/// Figures in warnings and error messages, written alike by every stage.

#include <cstdio>
#include <string>

namespace towerscan::engine {

/// `value` with two decimals, as the messages give their figures (mm, mrad, ratios).
[[nodiscard]] inline std::string twoDecimals(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", value);
  return text;
}

}  // namespace towerscan::engine
