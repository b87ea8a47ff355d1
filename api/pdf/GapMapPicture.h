#pragma once
/// The gap map of a seated check on a picture of its own, for the signed report: larger
/// than under the check picture (api/Plot.h), drawn by the same cells and colour scale
/// (api/PlotGapMap.h).

#include <nlohmann/json.hpp>

#include <string>

namespace towerscan::api {

/// An SVG of `check`'s gap map (a checkReportJson() document) in the plan frame of N's upper
/// face, seen from above: the cells coloured by N+1's gap, N's outline through its four
/// corners with their names, a scale bar and the colour scale. Empty when the check has no
/// gap map or no cell in it.
[[nodiscard]] std::string gapMapSvg(const nlohmann::json& check);

}  // namespace towerscan::api
