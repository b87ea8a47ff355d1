#pragma once
/// The JSON documents of analyses and assembly checks. The CLI's --json output
/// and the service's responses are built here, so they are the same document.

#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace towerscan::service {

/// The "method" block of the reports: every analysis parameter (analysisParamValues), the
/// contour and corner methods and the seed.
[[nodiscard]] nlohmann::json methodJson(const engine::AnalysisParams& params,
                                        const engine::Execution& execution);

/// Both faces of one scan: plane, contour summary, corners, warnings, timings.
[[nodiscard]] nlohmann::json analysisJson(const engine::ScanAnalysis& analysis,
                                          const engine::AnalysisParams& params,
                                          const engine::Execution& execution);

/// One scan as an assembly check names and summarises it, besides the face it uses.
struct ScanSummary {
  /// What identifies the scan where the check ran: the file path (CLI), the scan id
  /// (service).
  std::string scan;
  std::vector<engine::StageTiming> timings;
  /// The scan's own warnings (reading included); its faces' warnings come with each face.
  std::vector<std::string> warnings;
};

/// The summary of an analysis run in this process (CLI `check`).
[[nodiscard]] ScanSummary scanSummary(std::string scan, const engine::ScanAnalysis& analysis);

/// The summary of a stored analysis: an analysisJson() document, optionally with the
/// service's "read" block, whose warnings count as the scan's (as the CLI's do).
[[nodiscard]] ScanSummary scanSummaryFromJson(std::string scan, const nlohmann::json& analysis);

/// The complete assembly-check document (the shape in issue 3), the same for
/// `towerscan check --json` and GET /assembly-checks/{id}: "upper", "lower", "pairs",
/// "max_error_mm", …, "best_fit", "method", "timings_ms" ("assembly",
/// "upper_scan.<stage>", "lower_scan.<stage>"), "warnings" (the report's, then
/// "upper: "/"lower: " for the faces, then "upper_scan: "/"lower_scan: " for the scans).
[[nodiscard]] nlohmann::json checkReportJson(const ScanSummary& upper_scan,
                                             const engine::FaceAnalysis& upper_of_n,
                                             const ScanSummary& lower_scan,
                                             const engine::FaceAnalysis& lower_of_next,
                                             const engine::AssemblyReport& report,
                                             const engine::AnalysisParams& params,
                                             const engine::Execution& execution);

/// The inverse of one face inside analysisJson(): the service stores analyses as
/// JSON and rebuilds faces from it to run an assembly check later.
[[nodiscard]] engine::FaceAnalysis faceFromJson(const nlohmann::json& face);

/// A face's contour points, for GET /scans/{id}/faces/{face}/contour.
[[nodiscard]] nlohmann::json contourJson(const engine::FaceAnalysis& face);

}  // namespace towerscan::service
