// The signed PDF reports (api/pdf/ReportPdf.h) read back by poppler: every page drawn and
// inked, and the text carrying the JSON document's figures, verdicts and the files' SHA-256.
#include "api/pdf/ReportPdf.h"

#include "api/Plot.h"
#include "api/Svg.h"
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"
#include "service/ReportJson.h"
#include "tests/support/PdfSupport.h"

#include <gtest/gtest.h>

#include <regex>
#include <stdexcept>

namespace towerscan::api {
namespace {

using nlohmann::json;

// A 12.6 × 8.4 m section's four corners, each moved by `move_mm` (CornerName order).
engine::FaceAnalysis corners(engine::FaceSide side, const std::array<Eigen::Vector3d, 4>& move_mm) {
  engine::FaceAnalysis face;
  face.side = side;
  face.contour_method = "test";
  face.corner_method = "test";
  face.length_mm = 12600.0;
  face.width_mm = 8400.0;
  for (std::size_t c = 0; c < 4; ++c) {
    const double x = c == 1 || c == 2 ? 12600.0 : 0.0;
    const double y = c >= 2 ? 8400.0 : 0.0;
    face.corners[c].position_mm = Eigen::Vector3d(x, y, 0.0) + move_mm[c];
    face.corners[c].plan_mm = face.corners[c].position_mm.head<2>();
  }
  return face;
}

// Site mode, N+1's corners off by 3, 4, 13 and 1 mm: top_right beyond the 10 mm tolerance.
json checkDocument() {
  const std::array<Eigen::Vector3d, 4> none = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                               Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  const std::array<Eigen::Vector3d, 4> moved = {Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(0, 4, 0),
                                                Eigen::Vector3d(12, 5, 0),
                                                Eigen::Vector3d(0, 0, -1)};
  const engine::FaceAnalysis upper = corners(engine::FaceSide::Upper, none);
  const engine::FaceAnalysis lower = corners(engine::FaceSide::Lower, moved);
  engine::AssemblyParams site;
  site.mode = engine::PlacementMode::Site;
  service::ScanSummary a;
  a.scan = "3";
  service::ScanSummary b;
  b.scan = "4";
  json doc = service::checkReportJson(a, upper, b, lower, engine::checkAssembly(upper, lower, site),
                                      {}, {});
  doc["id"] = 7;
  doc["created_at"] = "2026-12-12T10:00:00.000Z";
  doc["segments"] = {{"upper", {{"tower", "<T&1>"}, {"segment", "S13"}, {"order", 13}}},
                     {"lower", {{"tower", "<T&1>"}, {"segment", "S14"}, {"order", 14}}}};
  return doc;
}

const std::string kShaN(64, 'a');
const std::string kShaNext = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

ReportTitle title() {
  return {"Brücke <A&B>",
          "<T&1>",
          "2026-12-12T10:00:05.000Z",
          {{"segment N (S13), scan 3", "upper.ply", kShaN},
           {"segment N+1 (S14), scan 4", "lower.ply", kShaNext}},
          nullptr};
}

void expectInkedPages(const std::filesystem::path& pdf, const testing::TempDir& dir) {
  const int pages = testing::pdfPages(pdf);
  ASSERT_GE(pages, 2);
  for (int page = 1; page <= pages; ++page) {
    const double ink = testing::pageInk(pdf, page, dir.path());
    EXPECT_GT(ink, 0.002) << "page " << page << " is blank";
    EXPECT_LT(ink, 0.5) << "page " << page;
  }
}

TEST(ReportPdfTest, CheckReportCarriesTheJsonFiguresOnInkedPages) {
  const json doc = checkDocument();
  const std::string pdf = checkReportPdf(doc, title(), checkPlotSvg(doc, nullptr, nullptr));
  ASSERT_EQ(pdf.substr(0, 5), "%PDF-");
  testing::TempDir dir;
  testing::writeFile(dir / "check.pdf", pdf);
  expectInkedPages(dir / "check.pdf", dir);
  const std::string text = testing::pdfText(dir / "check.pdf");
  EXPECT_NE(text.find("FAIL: out of tolerance"), std::string::npos) << text;
  EXPECT_EQ(text.find("PASS"), std::string::npos);
  // Each corner's table row: its error as the JSON has it, then pass, or FAIL beyond 10 mm.
  for (const json& p : doc["pairs"]) {
    const std::string corner = p["corner"].get<std::string>();
    const double error = p["error_mm"].get<double>();
    const std::regex row(corner + " +" + fixed(error, 2) + " .*" +
                         (error > 10.0 ? "FAIL" : "pass"));
    EXPECT_TRUE(std::regex_search(text, row)) << corner << " " << fixed(error, 2) << "\n" << text;
  }
  for (const std::string& expected :
       {kShaN, kShaNext, std::string("Brücke <A&B>"), std::string("S13 (order 13), scan 3"),
        std::string("10.00 mm on each corner"), std::string("Inspector's name"),
        std::string("Signature"), std::string("towerscan ") + std::string(softwareVersion()),
        std::string("page 1 of ")})
    EXPECT_NE(text.find(expected), std::string::npos) << expected;
}

// A tower of three: the first joint seated with a shim correction, the second broken.
json erectionDocument() {
  return json::parse(R"({
    "tower": "T2", "pass": false, "warnings": ["erection: the chain breaks between b and c"],
    "segments": [
      {"name": "a", "order": 1, "analysed": true, "problem": null, "placed": true},
      {"name": "b", "order": 2, "analysed": true, "problem": null, "placed": true},
      {"name": "c", "order": 3, "analysed": false, "problem": "io: c.ply: no such file", "placed": false}],
    "joints": [
      {"lower_segment": "a", "upper_segment": "b", "seated": true, "broken": null,
       "height_mm": 6000.0, "axis_offset_mm": [1.25, -0.5], "lean_mrad": 0.412,
       "verticality_limit_mm": 1.5, "joint_lean_mrad": 0.412, "twist_deg": 0.0021,
       "max_corner_step_mm": 1.87, "contact_ratio": 0.91, "pass": false},
      {"lower_segment": "b", "upper_segment": "c", "seated": false,
       "broken": "segment 'c' (order 3) is not analysed", "height_mm": null,
       "axis_offset_mm": null, "lean_mrad": null, "verticality_limit_mm": null,
       "joint_lean_mrad": null, "twist_deg": null, "max_corner_step_mm": null,
       "contact_ratio": null, "pass": null}],
    "top": null,
    "tolerances": {"verticality": "H/4000", "verticality_ratio": 4000.0, "verticality_mm": null,
                   "corner_step_mm": 3.0, "min_contact_ratio": 0.5},
    "corrections": [
      {"joint": 0, "lower_segment": "a", "upper_segment": "b", "reason": "the axis leaves the funnel",
       "method": "shims", "shims_mm": {"bottom_left": 2.3, "bottom_right": 0.0, "top_right": 0.0,
       "top_left": 2.3}, "shims_within_max": true, "max_shim_mm": 6.0, "shim_resolution_mm": 0.1,
       "machining_mm": {"bottom_left": 0.0, "bottom_right": 0.0, "top_right": 0.0, "top_left": 0.0},
       "lean_after_mrad": 0.031, "top_offset_after_mm": null}],
    "after_corrections": {"joints": [], "top": null, "pass": false,
                          "warnings": ["corrections: none above the break below segment 'c'"]}})");
}

TEST(ReportPdfTest, ErectionReportListsJointsTheBreakAndTheCorrections) {
  ReportTitle t = title();
  t.tower = "T2";
  t.method = {{"seed", 5}, {"faces", {{"band_mm", 60.0}}}};
  const std::string elevation =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"300\"><rect x=\"10\" "
      "y=\"10\" width=\"380\" height=\"280\" fill=\"#1f4e9c\"/></svg>";
  const std::string pdf = erectionReportPdf(erectionDocument(), t, elevation);
  testing::TempDir dir;
  testing::writeFile(dir / "erection.pdf", pdf);
  expectInkedPages(dir / "erection.pdf", dir);
  const std::string text = testing::pdfText(dir / "erection.pdf");
  const std::regex joint(R"(a ?/ ?b +6000 +1\.25, -0\.50 +1\.50 +0\.412 .*FAIL)");
  EXPECT_TRUE(std::regex_search(text, joint)) << text;
  const std::regex shims(R"(shims +2\.3 +0\.0 +0\.0 +2\.3 +0\.031)");
  EXPECT_TRUE(std::regex_search(text, shims)) << text;
  for (const std::string expected :
       {"FAIL: the tower is out of its tolerances", "unknown: the chain breaks",
        "Chain broken at b / c: segment 'c' (order 3) is not analysed", "io: c.ply: no such file",
        "After the corrections", "Elevation", "faces.band_mm = 60.0", "seed = 5", "H/4000",
        "Inspector's name"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected;
  EXPECT_NE(text.find(kShaNext), std::string::npos);
}

TEST(ReportPdfTest, RefusesADocumentOfAnotherShapeAndAPictureLibrsvgCannotRead) {
  try {
    (void)checkReportPdf(json{{"pairs", json::array()}}, title(), "");
    FAIL() << "a document without a verdict was drawn";
  } catch (const engine::Error& e) {
    EXPECT_EQ(e.stage(), "pdf");
  }
  EXPECT_THROW((void)erectionReportPdf(json::object(), title(), ""), engine::Error);
  EXPECT_THROW((void)erectionReportPdf(erectionDocument(), title(), "<svg"), std::runtime_error);
}

}  // namespace
}  // namespace towerscan::api
