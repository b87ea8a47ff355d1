#pragma once
/// The blocks the check and erection reports share (api/pdf/ReportPdf.h): figures as text,
/// the scan files, warnings, the method annex and the inspector's fields.

#include "api/pdf/PdfDocument.h"
#include "api/pdf/ReportPdf.h"

#include <nlohmann/json.hpp>

#include <string>

namespace towerscan::api::report {

/// A number with `decimals` digits (api/Svg.h's fixed()); "-" for null.
[[nodiscard]] std::string number(const nlohmann::json& value, int decimals);

/// `text`, or "(not given)" when empty.
[[nodiscard]] std::string orNotGiven(const std::string& text);

/// The document's metadata and footer: "towerscan 0.1.0 · <what> · tower T1 · date".
[[nodiscard]] PdfInfo documentInfo(const std::string& what, const ReportTitle& title);

/// The title block rows every report starts with: project, tower.
void addTitleRows(std::vector<std::pair<std::string, std::string>>& rows, const ReportTitle& title);
/// … and the ones it ends with: date, software.
void addClosingRows(std::vector<std::pair<std::string, std::string>>& rows,
                    const ReportTitle& title);

/// "Scan files": role, file, SHA-256 (whole, in a monospaced font).
void fileTable(PdfDocument& pdf, const std::vector<ReportFile>& files);

/// "Warnings": one paragraph each, or "none".
void warnings(PdfDocument& pdf, const nlohmann::json& list);

/// "Method parameters": every entry of `method` as "dotted.name = value"; nothing for null.
void methodAnnex(PdfDocument& pdf, const nlohmann::json& method);

/// "Inspection": name, signature, date and place to write on, and a box for remarks.
void inspection(PdfDocument& pdf, const std::string& subject);

}  // namespace towerscan::api::report
