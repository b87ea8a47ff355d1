// The signed report of a tower's virtual erection (api/pdf/ReportPdf.h).
#include "api/Svg.h"
#include "api/pdf/PdfDocument.h"
#include "api/pdf/ReportParts.h"
#include "api/pdf/ReportPdf.h"
#include "engine/core/Error.h"
#include "engine/core/Geometry.h"

#include <string>
#include <utility>
#include <vector>

namespace towerscan::api {
namespace {

using nlohmann::json;
using report::number;
using Rows = std::vector<std::pair<std::string, std::string>>;

// pass, FAIL or ? (unknown above a break), as `towerscan erect` prints them.
TableCell verdictCell(const json& pass) {
  if (!pass.is_boolean()) return {"?", {8.0, true, false, Tone::Muted}};
  return pass.get<bool>() ? TableCell{"pass", {8.0, true, false, Tone::Pass}}
                          : TableCell{"FAIL ✗", {8.0, true, false, Tone::Fail}};
}

std::string pair(const json& v, int decimals) {
  if (!v.is_array() || v.size() != 2) return "-";
  return number(v[0], decimals) + ", " + number(v[1], decimals);
}

std::string topText(const json& top) {
  if (!top.is_object()) return "unknown: the chain breaks below the top (see the joints)";
  return "at " + number(top.at("height_mm"), 0) + " mm: axis offset (" +
         pair(top.at("axis_offset_mm"), 2) + ") mm, " + number(top.at("offset_mm"), 2) +
         " mm against the limit of " + number(top.at("verticality_limit_mm"), 2) + " mm; lean " +
         number(top.at("lean_mrad"), 3) + " mrad";
}

Rows titleBlock(const json& erection, const ReportTitle& title) {
  Rows rows;
  report::addTitleRows(rows, title);
  const json& segments = erection.at("segments");
  std::size_t placed = 0;
  for (const json& s : segments) placed += s.value("placed", false) ? 1 : 0;
  rows.emplace_back("Segments", std::to_string(segments.size()) + ", bottom first; " +
                                    std::to_string(placed) + " placed in the tower");
  const json& t = erection.at("tolerances");
  rows.emplace_back("Tolerances", "verticality " + t.value("verticality", std::string("?")) +
                                      " of the height so far; corner step ≤ " +
                                      number(t.at("corner_step_mm"), 2) + " mm; contact ≥ " +
                                      fixed(100.0 * t.at("min_contact_ratio").get<double>(), 0) +
                                      " % of a joint's gap cells");
  const json& fixes = erection.at("corrections");
  if (!fixes.empty()) {
    rows.emplace_back("Shims", "to " + number(fixes[0].at("shim_resolution_mm"), 1) +
                                   " mm, at most " + number(fixes[0].at("max_shim_mm"), 1) +
                                   " mm; more re-machines the face");
  }
  rows.emplace_back("Top", topText(erection.at("top")));
  rows.emplace_back(
      "Method",
      "each segment seated on the one below by the seating rule; the "
      "tower frame is the bottom segment's lower face standing level" +
          std::string(title.method.is_object() ? " (every analysis parameter in the annex)" : ""));
  report::addClosingRows(rows, title);
  return rows;
}

void segmentTable(PdfDocument& pdf, const json& segments) {
  pdf.heading("Segments");
  std::vector<TableRow> rows;
  for (const json& s : segments) {
    const json problem = s.value("problem", json());
    rows.push_back({{s.at("order").dump(), {8.0}},
                    {s.at("name").get<std::string>(), {8.0}},
                    {s.value("analysed", false) ? "yes" : "no", {8.0}},
                    {s.value("placed", false) ? "yes" : "no", {8.0}},
                    {problem.is_string() ? problem.get<std::string>() : "", {7.5}}});
  }
  pdf.table({{"order", 0.07, true},
             {"segment", 0.3},
             {"analysed", 0.1},
             {"placed", 0.09},
             {"problem", 0.44}},
            rows);
}

void jointTable(PdfDocument& pdf, const json& joints) {
  pdf.heading("Joints");
  std::vector<TableRow> rows;
  std::vector<std::string> breaks;
  const TextStyle figure{8.0};
  for (const json& j : joints) {
    const std::string name =
        j.at("lower_segment").get<std::string>() + " / " + j.at("upper_segment").get<std::string>();
    const json contact = j.value("contact_ratio", json());
    rows.push_back(
        {{name, {7.5}},
         {number(j.at("height_mm"), 0), figure},
         {pair(j.at("axis_offset_mm"), 2), figure},
         {number(j.at("verticality_limit_mm"), 2), figure},
         {number(j.at("lean_mrad"), 3), figure},
         {number(j.at("joint_lean_mrad"), 3), figure},
         {number(j.at("twist_deg"), 4), figure},
         {number(j.at("max_corner_step_mm"), 2), figure},
         {contact.is_number() ? fixed(100.0 * contact.get<double>(), 0) + " %" : "-", figure},
         verdictCell(j.at("pass"))});
    if (j.value("broken", json()).is_string())
      breaks.push_back(name + ": " + j["broken"].get<std::string>());
  }
  pdf.table({{"joint (lower / upper)", 0.2},
             {"height mm", 0.08, true},
             {"axis offset x, y mm", 0.13, true},
             {"limit mm", 0.08, true},
             {"lean mrad", 0.08, true},
             {"joint lean mrad", 0.09, true},
             {"twist °", 0.08, true},
             {"max step mm", 0.08, true},
             {"contact", 0.08, true},
             {"verdict", 0.1}},
            rows);
  pdf.paragraph(
      "height, axis offset and lean: where the joint sits in the tower frame, against the "
      "design vertical (lean cumulative from the bottom); joint lean: this joint's own; "
      "limit: the verticality allowed at that height. \"-\" and \"?\": unknown above a break "
      "in the chain, never made up.",
      {8.0, false, false, Tone::Muted});
  for (const std::string& b : breaks)
    pdf.paragraph("Chain broken at " + b, {8.5, true, false, Tone::Fail});
}

void corrections(PdfDocument& pdf, const json& erection) {
  pdf.heading("Corrections");
  const json& fixes = erection.at("corrections");
  if (fixes.empty()) {
    pdf.paragraph(
        "None: no joint needs a shim or re-machining to keep the tower within its "
        "tolerances.",
        {8.5});
  } else {
    std::vector<TableRow> rows;
    for (const json& c : fixes) {
      const bool shims = c.at("method") == "shims";
      const json& at = shims ? c.at("shims_mm") : c.at("machining_mm");
      TableRow row = {{c.at("lower_segment").get<std::string>() + " / " +
                           c.at("upper_segment").get<std::string>(),
                       {7.5}},
                      {c.at("method").get<std::string>(), {8.0, true}}};
      for (const engine::CornerName corner : engine::kCornerNames)
        row.push_back({number(at.at(std::string(engine::cornerLabel(corner))), 1), {8.0}});
      row.push_back({number(c.at("lean_after_mrad"), 3), {8.0}});
      row.push_back({c.at("reason").get<std::string>(), {7.5}});
      rows.push_back(row);
    }
    pdf.table({{"joint (lower / upper)", 0.2},
               {"method", 0.1},
               {"bottom left mm", 0.09, true},
               {"bottom right mm", 0.09, true},
               {"top right mm", 0.09, true},
               {"top left mm", 0.09, true},
               {"lean after mrad", 0.09, true},
               {"reason", 0.25}},
              rows);
    pdf.paragraph(
        "At the lower segment's upper-face corners: shim thickness to place under each corner, "
        "or the depth to machine off it (re-machining).",
        {8.0, false, false, Tone::Muted});
  }
  const json& after = erection.at("after_corrections");
  if (fixes.empty()) return;
  pdf.fields({{"After the corrections", "top " + topText(after.at("top")) + ": " +
                                            (after.at("pass").get<bool>() ? "PASS" : "FAIL")}});
  for (const json& w : after.value("warnings", json::array()))
    pdf.paragraph("• " + w.get<std::string>(), {8.0, false, false, Tone::Muted});
}

}  // namespace

std::string erectionReportPdf(const json& erection, const ReportTitle& title,
                              std::string_view elevation_svg) {
  try {
    const std::string tower = erection.at("tower").get<std::string>();
    PdfDocument pdf(report::documentInfo("Erection of tower " + tower, title));
    pdf.title("Tower erection report",
              "The virtual erection of the tower from its segment scans: each segment seated on "
              "the one below, verticality, corner steps, contact, and the corrections.");
    const bool pass = erection.at("pass").get<bool>();
    pdf.banner(pass ? "PASS: the tower is within its tolerances"
                    : "FAIL: the tower is out of its tolerances ✗",
               "top " + topText(erection.at("top")), pass);
    pdf.heading("Title block");
    pdf.fields(titleBlock(erection, title));
    report::fileTable(pdf, title.files);
    segmentTable(pdf, erection.at("segments"));
    jointTable(pdf, erection.at("joints"));
    corrections(pdf, erection);
    if (!elevation_svg.empty()) {
      pdf.heading("Elevation", 400.0);
      pdf.picture(elevation_svg,
                  "The axis offset against the height in two views, with the tolerance funnel "
                  "and each joint marked.",
                  620.0);
    }
    report::warnings(pdf, erection.value("warnings", json::array()));
    report::methodAnnex(pdf, title.method);
    report::inspection(pdf, "this erection of tower " + tower);
    return pdf.finish();
  } catch (const json::exception& e) {
    throw engine::Error("pdf", std::string("not an erection document: ") + e.what());
  }
}

}  // namespace towerscan::api
