#pragma once
/// Every analysis parameter by the name the report's `method` echoes it under, so that the
/// CLI sets (`--param NAME=VALUE`) exactly what the report shows.

#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace towerscan::service {

using ParamField =
    std::variant<double*, std::size_t*, int*, bool*, std::vector<double>*, Eigen::Vector3d*>;

struct AnalysisParam {
  /// Dotted path in `method` ("faces.band_mm"); the names of the reports before the nested
  /// parameters ("denoise_leaf_mm", "alpha_mm", "extremum_gamma") are kept as they were.
  std::string_view name;
  ParamField (*field)(engine::AnalysisParams&);
};

/// All of them, in the order of the stages.
[[nodiscard]] const std::vector<AnalysisParam>& analysisParamTable();

/// Sets the parameter `name` from `value` (a number, true/false, or comma-separated numbers
/// for alphas_mm and faces.axis.up_hint). Throws engine::Error("params", …) naming an unknown
/// parameter or a value that is not of its type.
void setAnalysisParam(engine::AnalysisParams& params, std::string_view name,
                      std::string_view value);

/// As setAnalysisParam, from "NAME=VALUE".
void setAnalysisParam(engine::AnalysisParams& params, std::string_view assignment);

/// Every parameter of the table as a JSON object, dotted names nested.
[[nodiscard]] nlohmann::json analysisParamValues(const engine::AnalysisParams& params);

}  // namespace towerscan::service
