#pragma once
/// The `stations` section of an analysis report (CLI --json and the stored analysis).

#include "engine/registration/Stations.h"

#include <nlohmann/json.hpp>

namespace towerscan::service {

/// The report section: per station its file, points, transform (row-major, mm), scanner
/// position (`origin_mm`, scan frame, mm, null when the file carries none) and, when ICP
/// ran, its figures and warnings.
[[nodiscard]] nlohmann::json stationsJson(const engine::StationsScan& scan);

}  // namespace towerscan::service
