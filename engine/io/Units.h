#pragma once
/// Length units of scan files; the engine itself always works in millimetres.

#include <optional>
#include <string_view>

namespace towerscan::engine {

enum class Units { Millimetres, Metres };

/// Millimetres per file unit.
[[nodiscard]] constexpr double unitScaleMm(Units units) {
  return units == Units::Metres ? 1000.0 : 1.0;
}

/// "mm" or "m"; nullopt for anything else.
[[nodiscard]] constexpr std::optional<Units> parseUnits(std::string_view text) {
  if (text == "mm") return Units::Millimetres;
  if (text == "m") return Units::Metres;
  return std::nullopt;
}

}  // namespace towerscan::engine
