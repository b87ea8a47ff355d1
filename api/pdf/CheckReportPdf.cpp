// The signed report of one assembly check (api/pdf/ReportPdf.h).
#include "api/Svg.h"
#include "api/pdf/GapMapPicture.h"
#include "api/pdf/PdfDocument.h"
#include "api/pdf/ReportParts.h"
#include "api/pdf/ReportPdf.h"
#include "engine/core/Error.h"

#include <string>
#include <utility>
#include <vector>

namespace towerscan::api {
namespace {

using nlohmann::json;
using report::number;
using Rows = std::vector<std::pair<std::string, std::string>>;

// "S13 (order 13), scan 3: its upper end face, 12600.3 × 8398.1 mm" (service) or the path (CLI).
std::string segmentText(const json& check, const char* side) {
  const json& face = check.at(side);
  // The service names a scan by its id, the CLI by its file path.
  const json scan_ref = face.value("scan", json(""));
  const std::string scan = scan_ref.is_string() ? scan_ref.get<std::string>() : scan_ref.dump();
  const json segment = check.value("segments", json::object()).value(side, json());
  std::string out = scan;
  if (segment.is_object()) {
    out = segment.value("segment", "");
    if (segment.value("order", json()).is_number())
      out += " (order " + segment["order"].dump() + ")";
    out += ", scan " + scan;
  }
  return out + ": its " + side + " end face, " + number(face.value("length_mm", json()), 1) +
         " × " + number(face.value("width_mm", json()), 1) + " mm, corners by " +
         face.value("corner_method", "?");
}

std::string placementText(const json& placement) {
  if (placement.value("mode", "") != "seated")
    return "site: the two scans compared as they lie, in one frame";
  const json& o = placement.at("orientation");
  return "seated: N+1's lower face set on N's upper face, rule " +
         placement.value("rule", std::string("?")) + "; N+1 turned " +
         number(o.at("chosen_deg"), 0) + "° against N (" +
         (o.value("ambiguous", false) ? "ambiguous" : "clear") +
         (o.value("hint_used", false) ? ", decided by the design x hints" : "") + ")";
}

Rows titleBlock(const json& check, const ReportTitle& title) {
  Rows rows;
  report::addTitleRows(rows, title);
  rows.emplace_back("Segment N (below)", segmentText(check, "upper"));
  rows.emplace_back("Segment N+1 (set on N)", segmentText(check, "lower"));
  if (check.contains("id")) {
    const json finished = check.value("finished_at", json());
    rows.emplace_back("Check", check["id"].dump() + " (" + check.value("kind", "manual") +
                                   "), created " + check.value("created_at", "?") + ", finished " +
                                   (finished.is_string() ? finished.get<std::string>() : "-"));
  }
  rows.emplace_back("Tolerance", number(check.at("tolerance_mm"), 2) +
                                     " mm on each corner's 3-D error; every corner must pass");
  if (check.contains("placement"))
    rows.emplace_back("Placement", placementText(check["placement"]));
  const json& method = check.at("method");
  rows.emplace_back(
      "Method", "contour " + method.value("contour", "?") + ", corners " +
                    method.value("corners", "?") + ", seed " + method.value("seed", json()).dump() +
                    "; N: " + method.value("upper_contour_method", "?") + ", " +
                    method.value("upper_corner_method", "?") +
                    "; N+1: " + method.value("lower_contour_method", "?") + ", " +
                    method.value("lower_corner_method", "?") + " (every parameter in the annex)");
  report::addClosingRows(rows, title);
  return rows;
}

void verdict(PdfDocument& pdf, const json& check) {
  const bool pass = check.at("within_tolerance").get<bool>();
  const double tolerance = check.at("tolerance_mm").get<double>();
  std::string over;
  for (const json& p : check.at("pairs")) {
    if (p.at("error_mm").get<double>() > tolerance)
      over += (over.empty() ? "" : ", ") + p.at("corner").get<std::string>();
  }
  const std::string largest = "largest corner error " + number(check.at("max_error_mm"), 2) +
                              " mm, smallest " + number(check.at("min_error_mm"), 2) + " mm; ";
  pdf.banner(pass ? "PASS: within tolerance" : "FAIL: out of tolerance ✗",
             pass ? largest + "every corner within the tolerance of " + fixed(tolerance, 2) + " mm"
                  : largest + "over the tolerance of " + fixed(tolerance, 2) + " mm at " + over,
             pass);
}

void cornerTable(PdfDocument& pdf, const json& check) {
  pdf.heading("Corners");
  const double tolerance = check.at("tolerance_mm").get<double>();
  const json& residuals = check.at("best_fit").at("residuals_mm");
  std::vector<TableRow> rows;
  for (const json& p : check.at("pairs")) {
    const std::string corner = p.at("corner").get<std::string>();
    const bool pass = p.at("error_mm").get<double>() <= tolerance;
    const TextStyle figure{8.5};
    const TextStyle error{8.5, !pass, false, pass ? Tone::Ink : Tone::Fail};
    rows.push_back(
        {{corner, figure},
         {number(p.at("error_mm"), 2), error},
         {number(p.value("dx_mm", json()), 2), figure},
         {number(p.value("dy_mm", json()), 2), figure},
         {number(p.value("dz_mm", json()), 2), figure},
         {number(p.value("in_plane_mm", json()), 2), figure},
         {number(p.value("gap_mm", json()), 2), figure},
         {number(residuals.value(corner, json()), 2), figure},
         {pass ? "pass" : "FAIL ✗", {8.5, true, false, pass ? Tone::Pass : Tone::Fail}}});
  }
  pdf.table({{"corner", 0.15},
             {"error mm", 0.1, true},
             {"dx mm", 0.1, true},
             {"dy mm", 0.1, true},
             {"dz mm", 0.1, true},
             {"in-plane mm", 0.11, true},
             {"gap mm", 0.1, true},
             {"best-fit residual mm", 0.12, true},
             {"verdict", 0.12}},
            rows);
  const json& fit = check.at("best_fit");
  const json& t = fit.at("translation_mm");
  pdf.paragraph(
      "error = |delta|, delta = N+1's corner minus N's corner in N's scan frame (dx, dy, dz); "
      "moving N+1's corner by -delta brings it into place. in-plane: the step between the outer "
      "plates; gap: N+1's corner above N's along N's face normal. Best fit of N+1 onto N: "
      "rotation " +
          number(fit.at("rotation_deg"), 3) + "°, translation (" + number(t.at(0), 2) + ", " +
          number(t.at(1), 2) + ", " + number(t.at(2), 2) + ") mm, residual rms " +
          number(fit.at("rms_mm"), 2) +
          " mm: small residuals beside large errors mean N+1 is misplaced; residuals near the "
          "errors mean the two sections differ in shape.",
      {8.0, false, false, Tone::Muted});
}

void placementAndJoint(PdfDocument& pdf, const json& check) {
  Rows rows;
  if (check.contains("placement")) {
    const json& p = check["placement"];
    rows.emplace_back(
        "Lean of N+1",
        number(p.at("lean_mrad"), 3) + " mrad: " + number(p.at("lean_mm_at_top"), 2) +
            " mm at its top, " + number(p.at("lean_height_mm"), 0) + " mm up" +
            (p.value("lean_height_measured", false) ? " (measured height)" : " (nominal height)"));
    rows.emplace_back("Twist", number(p.at("twist_deg"), 4) + "° about N's face normal");
  }
  const json joint = check.value("joint", json());
  if (joint.is_object()) {
    if (joint.value("contact_ratio", json()).is_number()) {
      rows.emplace_back("Contact",
                        fixed(100.0 * joint["contact_ratio"].get<double>(), 1) + " % of " +
                            joint.at("cells_with_verdict").dump() + " cells at a gap ≤ " +
                            number(joint.at("contact_gap_mm"), 2) + " mm (" +
                            joint.at("cells_without_verdict").dump() + " cells without a verdict)");
      rows.emplace_back("Gap", number(joint.at("min_gap_mm"), 2) + " to " +
                                   number(joint.at("max_gap_mm"), 2) + " mm, wedge " +
                                   number(joint.at("wedge_mrad"), 3) + " mrad");
    } else {
      rows.emplace_back("Contact", "no cell has a contact verdict");
    }
    for (const auto& [side, name] : {std::pair{"upper", "Face of N"}, {"lower", "Face of N+1"}}) {
      const json face = joint.value(side, json());
      if (!face.is_object()) continue;
      rows.emplace_back(name, "flatness rms " + number(face.value("flatness_rms_mm", json()), 2) +
                                  " mm, peak to valley " +
                                  number(face.value("flatness_peak_to_valley_mm", json()), 2) +
                                  " mm; perpendicularity " +
                                  number(face.value("perpendicularity_mrad", json()), 3) +
                                  " mrad (" + number(face.value("perpendicularity_mm", json()), 2) +
                                  " mm across the section)");
    }
  }
  if (rows.empty()) return;
  pdf.heading("Placement and joint");
  pdf.fields(rows);
}

void pictures(PdfDocument& pdf, const json& check, std::string_view check_svg) {
  if (!check_svg.empty()) {
    pdf.heading("Check picture", 480.0);
    pdf.picture(check_svg,
                "In plan, in the frame of N's upper face seen from above (x along the longer "
                "side): N solid blue, N+1 dashed orange, each corner's error in mm, the error "
                "vectors exaggerated by the factor the picture states.",
                600.0);
  }
  const std::string gap = gapMapSvg(check);
  if (gap.empty()) return;
  pdf.heading("Gap map", 350.0);
  pdf.picture(gap,
              "Each cell of N's upper face coloured by N+1's gap over it after seating, in eight "
              "even steps from the map's least to its largest gap (dark: touching); hatched: no "
              "contact verdict. Cells of " +
                  number(check["joint"]["gap_map"].at("cell_mm"), 0) + " mm.",
              560.0);
}

}  // namespace

std::string checkReportPdf(const json& check, const ReportTitle& title,
                           std::string_view check_svg) {
  try {
    const std::string what =
        check.contains("id") ? "Assembly check " + check["id"].dump() : "Assembly check";
    PdfDocument pdf(report::documentInfo(what, title));
    pdf.title("Assembly check report",
              "Segment N+1 set on segment N before lifting: how far each corner of N+1 sits "
              "from its partner on N, in mm, against the tolerance.");
    verdict(pdf, check);
    pdf.heading("Title block");
    pdf.fields(titleBlock(check, title));
    report::fileTable(pdf, title.files);
    cornerTable(pdf, check);
    placementAndJoint(pdf, check);
    pictures(pdf, check, check_svg);
    report::warnings(pdf, check.value("warnings", json::array()));
    report::methodAnnex(pdf, check.at("method"));
    report::inspection(pdf, "this assembly check");
    return pdf.finish();
  } catch (const json::exception& e) {
    throw engine::Error("pdf", std::string("not an assembly-check report: ") + e.what());
  }
}

}  // namespace towerscan::api
