#pragma once
/// The --pdf reports of `towerscan check` and `towerscan erect`: the same documents as the
/// service's report.pdf routes (api/pdf/ReportPdf.h), titled by the command line.

#include "engine/pipeline/Analyze.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace towerscan::server {

/// Lower-case hex SHA-256 of the file's bytes. Throws engine::Error("pdf", "cannot read FILE").
[[nodiscard]] std::string fileSha256(const std::filesystem::path& file);

/// `check --pdf FILE`: the signed report of `report` (a checkReportJson() document) dated
/// now, with its picture, naming the files given for each scan (a station manifest as
/// itself) with their SHA-256. Throws engine::Error("pdf", …) when FILE cannot be written.
void writeCheckPdf(const std::filesystem::path& file, nlohmann::json report,
                   const engine::ScanAnalysis& upper, const engine::ScanAnalysis& lower,
                   const std::vector<std::string>& upper_files,
                   const std::vector<std::string>& lower_files, const std::string& project,
                   const std::string& tower);

/// `erect --pdf FILE`: the signed report of `erection` (an erectionJson() document) dated
/// now, naming `scans` (bottom first) with their SHA-256 and listing `method`.
void writeErectionPdf(const std::filesystem::path& file, const nlohmann::json& erection,
                      const std::vector<std::string>& scans, const nlohmann::json& method,
                      const std::string& project);

}  // namespace towerscan::server
