#include "api/pdf/ReportParts.h"

#include "api/Svg.h"

namespace towerscan::api {

std::string_view softwareVersion() {
  return TOWERSCAN_VERSION;
}

namespace report {
namespace {

using nlohmann::json;

std::string scalar(const json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (!value.is_array()) return value.dump();
  std::string out;
  for (const json& item : value) out += (out.empty() ? "" : ", ") + scalar(item);
  return out;
}

void flatten(const json& value, const std::string& prefix, std::vector<std::string>& out) {
  if (!value.is_object()) {
    out.push_back(prefix + " = " + scalar(value));
    return;
  }
  for (const auto& [key, item] : value.items())
    flatten(item, prefix.empty() ? key : prefix + "." + key, out);
}

}  // namespace

std::string number(const json& value, int decimals) {
  return value.is_number() ? fixed(value.get<double>(), decimals) : "-";
}

std::string orNotGiven(const std::string& text) {
  return text.empty() ? "(not given)" : text;
}

PdfInfo documentInfo(const std::string& what, const ReportTitle& title) {
  const std::string software = "towerscan " + std::string(softwareVersion());
  std::string footer = software + " · " + what;
  if (!title.tower.empty()) footer += " · tower " + title.tower;
  if (!title.date.empty()) footer += " · " + title.date;
  return {what, title.project.empty() ? what : title.project + ": " + what, software, title.date,
          footer};
}

void addTitleRows(std::vector<std::pair<std::string, std::string>>& rows,
                  const ReportTitle& title) {
  rows.emplace_back("Project", orNotGiven(title.project));
  rows.emplace_back("Tower", orNotGiven(title.tower));
}

void addClosingRows(std::vector<std::pair<std::string, std::string>>& rows,
                    const ReportTitle& title) {
  rows.emplace_back("Date", orNotGiven(title.date));
  rows.emplace_back("Software", "towerscan " + std::string(softwareVersion()));
}

void fileTable(PdfDocument& pdf, const std::vector<ReportFile>& files) {
  pdf.heading("Scan files");
  if (files.empty()) {
    pdf.paragraph("No scan file is known to this report.", {8.5, false, false, Tone::Muted});
    return;
  }
  std::vector<TableRow> rows;
  for (const ReportFile& f : files) {
    rows.push_back({{f.role, {8.0}}, {f.name, {8.0}}, {f.sha256, {6.4, false, true}}});
  }
  pdf.table({{"role", 0.18}, {"file", 0.27}, {"SHA-256", 0.55}}, rows);
}

void warnings(PdfDocument& pdf, const json& list) {
  pdf.heading("Warnings", 50.0);
  if (!list.is_array() || list.empty()) {
    pdf.paragraph("none", {8.5, false, false, Tone::Muted});
    return;
  }
  for (const json& w : list) pdf.paragraph("• " + scalar(w), {8.5});
}

void methodAnnex(PdfDocument& pdf, const json& method) {
  if (!method.is_object()) return;
  std::vector<std::string> lines;
  flatten(method, "", lines);
  pdf.heading("Method parameters");
  pdf.paragraph(
      "Every parameter of the analysis, by the name `--param NAME=VALUE` sets it by "
      "(docs/REPORT.md, \"method\"); lengths in mm. The same scans, parameters and seed give "
      "the same figures.",
      {8.0, false, false, Tone::Muted});
  pdf.columns(lines, 2, {6.6});
}

void inspection(PdfDocument& pdf, const std::string& subject) {
  pdf.heading("Inspection", 220.0);
  pdf.paragraph("Inspected by the undersigned: " + subject +
                    ", its figures above and the scan files by their SHA-256.",
                {9.0});
  pdf.signature({"Inspector's name", "Signature", "Date", "Place"}, 70.0);
}

}  // namespace report
}  // namespace towerscan::api
