#pragma once
/// truth.json of `towerscan synth`: the exact corners, corner errors and outlines of a
/// synthetic pair (fields described in docs/SYNTH.md).

#include "engine/synth/SegmentSynth.h"

#include <nlohmann/json.hpp>

#include <string>

namespace towerscan::api {

/// The files `towerscan synth` wrote for one scan; empty `ptx` when none was written.
struct SynthFiles {
  std::string upper_ply = "upper.ply";
  std::string lower_ply = "lower.ply";
  std::string upper_ptx;
  std::string lower_ptx;
};

/// The whole truth document: "upper" (segment N), "lower" (segment N+1), "corner_errors"
/// (the shape of `check --json`'s "pairs"), "max_error_mm", "min_error_mm",
/// "design_to_scan", "parameters" and "warnings".
[[nodiscard]] nlohmann::json synthTruthJson(const engine::SynthPair& pair,
                                            const engine::SynthParams& params,
                                            const SynthFiles& files);

/// One "face" object of synthTruthJson back as a FaceTruth (for tests and benches).
[[nodiscard]] engine::FaceTruth faceTruthFromJson(const nlohmann::json& face);

}  // namespace towerscan::api
