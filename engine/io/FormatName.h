#pragma once
/// A format's name read back: storage keeps formats by formatName().

#include "engine/io/ScanReader.h"

#include <optional>
#include <string_view>

namespace towerscan::engine {

/// The format formatName() names; nullopt for any other text.
[[nodiscard]] std::optional<ScanFormat> formatFromName(std::string_view name);

}  // namespace towerscan::engine
