#pragma once
/// The signed reports (issue 18) as PDF, an edge format like the JSON: an assembly check's
/// (`towerscan check --pdf`, GET /api/v1/assembly-checks/{id}/report.pdf) and a tower
/// erection's (`towerscan erect --pdf`). Each is drawn from the same JSON document the CLI
/// prints and the service returns, and from the SVG pictures already drawn for it
/// (api/Plot.h), so the figures agree with them. docs/REPORT.md, "The signed report".

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace towerscan::api {

inline constexpr const char* kPdfContentType = "application/pdf";

/// One scan file the report names, so the signed figures can be traced to their data.
struct ReportFile {
  /// What the file is in the report: "segment N (S13), scan 3", "segment 2".
  std::string role;
  /// The file's name as uploaded or its path as given on the command line.
  std::string name;
  /// Lower-case hex SHA-256 of the file's bytes.
  std::string sha256;
};

/// What the title block says besides the document.
struct ReportTitle {
  /// Empty: "(not given)".
  std::string project;
  /// Empty: "(not given)".
  std::string tower;
  /// ISO 8601, UTC: when the check finished (service) or the run (CLI).
  std::string date;
  std::vector<ReportFile> files;
  /// The analysis parameters (service::methodJson()) when the document has no "method" of
  /// its own (an erection); null: none listed.
  nlohmann::json method;
};

/// "0.1.0": the version `towerscan --version` prints.
[[nodiscard]] std::string_view softwareVersion();

/// The report of `check`, a checkReportJson() document (with the service's checkJson()
/// fields when it has them): title block, verdict, scan files with SHA-256, the corner
/// table with pass/fail, placement and joint, `check_svg` (checkPlotSvg()) and the gap map,
/// warnings, every method parameter and the inspector's fields. Throws engine::Error("pdf",
/// …) on a document of another shape, std::runtime_error when cairo or librsvg fail.
[[nodiscard]] std::string checkReportPdf(const nlohmann::json& check, const ReportTitle& title,
                                         std::string_view check_svg);

/// The report of `erection`, an erectionJson() document: title block, verdict, scan files,
/// segments, the joints with pass/fail, the top, the corrections and the predicted result
/// after them, `elevation_svg` when not empty, warnings, the method parameters
/// (`title.method`) and the inspector's fields. Throws as checkReportPdf().
[[nodiscard]] std::string erectionReportPdf(const nlohmann::json& erection,
                                            const ReportTitle& title,
                                            std::string_view elevation_svg);

}  // namespace towerscan::api
