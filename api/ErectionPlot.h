#pragma once
/// The erection elevation (GET /api/v1/towers/{tower}/erection.svg): the tower's axis offset
/// against height in two views (x and y of the tower frame), the verticality funnel, and each
/// joint marked by its verdict; above a break in the chain nothing is drawn.

#include "engine/assembly/Erection.h"

#include <string>
#include <vector>

namespace towerscan::api {

[[nodiscard]] std::string erectionSvg(const std::string& tower,
                                      const std::vector<engine::ErectionSegment>& segments,
                                      const engine::ErectionResult& erection);

}  // namespace towerscan::api
