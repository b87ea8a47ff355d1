#pragma once
/// The erection document (issue 18): `towerscan erect --json` and GET
/// /api/v1/towers/{tower}/erection. Fields in docs/API.md ("Erection"); unknown figures (above
/// a break in the chain) are null, never made up.

#include "engine/assembly/Erection.h"
#include "engine/assembly/ErectionCorrections.h"
#include "engine/synth/TowerSynth.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace towerscan::api {

/// {tower, segments, joints, top, tolerances, pass, corrections, after_corrections, warnings}.
[[nodiscard]] nlohmann::json erectionJson(const std::string& tower,
                                          const std::vector<engine::ErectionSegment>& segments,
                                          const engine::ErectionResult& erection,
                                          const engine::CorrectionResult& corrections,
                                          const engine::CorrectionParams& correction_params);

/// truth.json of `towerscan synth-tower`: "segments" (the scan files, bottom first),
/// "top_axis_offset_mm", "top_height_mm", "top_lean_mrad", "joints" (each with "lean_mrad",
/// the cumulative lean, "joint_lean_mrad", "axis_offset_mm", "height_mm"), "design_x" per
/// scan, the drawn "faces", "parameters" and "warnings" (docs/SYNTH.md, "Towers").
[[nodiscard]] nlohmann::json towerTruthJson(const engine::TowerSynthTruth& truth,
                                            const engine::TowerSynthParams& params,
                                            const std::vector<std::string>& files);

}  // namespace towerscan::api
