#pragma once
/// The JSON documents of analyses and assembly checks. The CLI's --json output
/// and the service's responses are built here, so they are the same document.

#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"

#include <nlohmann/json.hpp>

#include <string>

namespace towerscan::api {

/// Both faces of one scan: plane, contour summary, corners, warnings, timings.
[[nodiscard]] nlohmann::json analysisJson(const engine::ScanAnalysis& analysis,
                                          const engine::AnalysisParams& params);

/// The assembly report (the shape in issue 3): "upper", "lower", "pairs",
/// "max_error_mm", …, "best_fit", "method", "timings_ms", "warnings".
[[nodiscard]] nlohmann::json assemblyJson(const std::string& upper_scan,
                                          const engine::FaceAnalysis& upper_of_n,
                                          const std::string& lower_scan,
                                          const engine::FaceAnalysis& lower_of_next,
                                          const engine::AssemblyReport& report,
                                          const engine::AnalysisParams& params);

/// Adds one scan's stage timings ("<prefix>.<stage>") and warnings to an assemblyJson()
/// document, for callers that ran the analyses themselves (CLI `check`, the service).
void addScanTimings(nlohmann::json& report, const std::string& prefix,
                    const engine::ScanAnalysis& analysis);

/// The inverse of one face inside analysisJson(): the service stores analyses as
/// JSON and rebuilds faces from it to run an assembly check later.
[[nodiscard]] engine::FaceAnalysis faceFromJson(const nlohmann::json& face);

/// A face's contour points, for GET /scans/{id}/faces/{face}/contour.
[[nodiscard]] nlohmann::json contourJson(const engine::FaceAnalysis& face);

}  // namespace towerscan::api
