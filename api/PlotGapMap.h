#pragma once
/// The gap map of a seated check in the check picture (api/Plot.cpp): N's upper-face grid
/// cells coloured by N+1's gap over them, and the colour scale that reads them in mm.

#include "api/Svg.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <functional>

namespace towerscan::api {

/// Plan millimetres (N's upper-face plan frame) to picture pixels.
using PlanToPixels = std::function<Eigen::Vector2d(const Eigen::Vector2d&)>;

/// The hatch that marks cells without a contact verdict; call inside <defs>.
void gapMapDefs(SvgWriter& svg);

/// The cells of `joint` (a checkReportJson() "joint"): group "gap-map", one path per colour
/// step ("gap-step-<i>", data-min-mm/data-max-mm its range, data-cells its count) and the
/// cells without a verdict hatched ("gap-no-verdict"). Nothing when the map is empty.
void gapMapCells(SvgWriter& svg, const nlohmann::json& joint, const PlanToPixels& to_px);

/// The colour scale, `width_px` long with its left end at (x, y): group "gap-scale", a
/// tick with the gap in mm at every other step edge, the contact threshold g marked, and
/// the hatch swatch for cells without a verdict.
void gapMapScale(SvgWriter& svg, const nlohmann::json& joint, double x, double y, double width_px);

}  // namespace towerscan::api
