#pragma once
/// The --svg pictures of `towerscan analyze` and `towerscan check`: the same drawings as
/// the service's plot.svg routes (api/Plot.h), from the same report and faces.

#include "engine/pipeline/Analyze.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::server {

/// Writes `text` to `file`; throws engine::Error(stage, "cannot write FILE").
void writeText(const std::filesystem::path& file, const std::string& text, const char* stage);

/// The picture of `report` (a checkReportJson() document, dated by its "created_at") with
/// the outlines of N's upper and N+1's lower face.
[[nodiscard]] std::string checkSvg(const nlohmann::json& report, const engine::ScanAnalysis& upper,
                                   const engine::ScanAnalysis& lower);

/// `check --svg FILE`: the picture of `report` (a checkReportJson() document) dated now,
/// with the outlines of N's upper and N+1's lower face. Throws engine::Error("svg", …)
/// when FILE cannot be written.
void writeCheckSvg(const std::filesystem::path& file, nlohmann::json report,
                   const engine::ScanAnalysis& upper, const engine::ScanAnalysis& lower);

/// FILE with "-<side>" before its extension: faces.svg → faces-upper.svg.
[[nodiscard]] std::filesystem::path faceSvgPath(const std::filesystem::path& file,
                                                std::string_view side);

/// `analyze --svg FILE`: one picture per face found, at faceSvgPath(FILE, side), dated now.
/// Returns the files written. Throws engine::Error("svg", …) when one cannot be written.
std::vector<std::filesystem::path> writeFaceSvgs(const std::filesystem::path& file,
                                                 const std::string& scan,
                                                 const engine::ScanAnalysis& analysis);

}  // namespace towerscan::server
