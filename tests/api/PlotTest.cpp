#include "api/Plot.h"

#include "api/Svg.h"
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"
#include "service/ReportJson.h"
#include "tests/api/PlotTestSupport.h"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace towerscan::api {
namespace {

using nlohmann::json;
using service::checkReportJson;
using service::ScanSummary;
using testing::elementText;
using testing::openTag;
using testing::wellFormedXml;

// A 12.6 × 8.4 m section with one inner cell, its corners moved by `moves` (CornerName order).
engine::FaceAnalysis section(engine::FaceSide side, const std::array<Eigen::Vector3d, 4>& moves) {
  engine::FaceAnalysis face;
  face.side = side;
  face.face_points = 50000;
  face.contour_method = "test";
  face.corner_method = "test";
  face.length_mm = 12600.0;
  face.width_mm = 8400.0;
  const std::array<Eigen::Vector3d, 4> at = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(12600, 0, 0),
                                             Eigen::Vector3d(12600, 8400, 0),
                                             Eigen::Vector3d(0, 8400, 0)};
  engine::Ring outer;
  for (std::size_t c = 0; c < 4; ++c) {
    face.corners[c].position_mm = at[c] + moves[c];
    face.corners[c].plan_mm = face.corners[c].position_mm.head<2>();
    face.corners[c].uncertainty_mm = 0.5;
    outer.vertices_mm.push_back(face.corners[c].plan_mm);
  }
  engine::Ring cell;
  cell.is_outer = false;
  cell.vertices_mm = {{1000, 1000}, {1000, 7400}, {11600, 7400}, {11600, 1000}};
  face.rings = {outer, cell};
  return face;
}

// Eigen leaves default-constructed vectors uninitialised.
const std::array<Eigen::Vector3d, 4> kNoMoves = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};

struct Check {
  json report;
  engine::FaceAnalysis upper_face;
  engine::FaceAnalysis lower_face;
};

// N+1's corners off by 3, 4, 13 and 1 mm: top_right beyond the 10 mm tolerance.
Check makeCheck(const std::array<Eigen::Vector3d, 4>& moves) {
  const engine::FaceAnalysis upper = section(engine::FaceSide::Upper, kNoMoves);
  const engine::FaceAnalysis lower = section(engine::FaceSide::Lower, moves);
  // Both faces in one frame, the corner moves as they lie: site mode.
  engine::AssemblyParams site;
  site.mode = engine::PlacementMode::Site;
  const engine::AssemblyReport report = engine::checkAssembly(upper, lower, site);
  const engine::AnalysisParams params;
  Check check;
  ScanSummary upper_scan;
  upper_scan.scan = "3";
  ScanSummary lower_scan;
  lower_scan.scan = "4";
  check.report = checkReportJson(upper_scan, upper, lower_scan, lower, report, params, {});
  check.report["id"] = 7;
  check.report["created_at"] = "2026-12-12T10:00:00.000Z";
  check.report["segments"] = {{"upper", {{"tower", "<T&1>"}, {"segment", "S13"}, {"order", 13}}},
                              {"lower", {{"tower", "<T&1>"}, {"segment", "S14"}, {"order", 14}}}};
  check.upper_face = upper;
  check.lower_face = lower;
  return check;
}

const std::array<Eigen::Vector3d, 4> kOneOut = {Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(0, 4, 0),
                                                Eigen::Vector3d(12, 5, 0),
                                                Eigen::Vector3d(0, 0, -1)};

TEST(PlotTest, ExaggerationIsARoundFactorDrawingTheLargestErrorAtMostFivePercent) {
  EXPECT_EQ(errorExaggeration(13.0, 12600.0), 20.0);   // 48.5 wanted
  EXPECT_EQ(errorExaggeration(0.5, 12600.0), 1000.0);  // 1260 wanted
  EXPECT_EQ(errorExaggeration(2.0, 12600.0), 200.0);   // 315 wanted
  EXPECT_EQ(errorExaggeration(5.0, 12600.0), 100.0);   // 126 wanted
  EXPECT_EQ(errorExaggeration(0.0, 12600.0), 1.0);
  EXPECT_EQ(errorExaggeration(1000.0, 12600.0), 1.0);  // already visible
}

TEST(PlotTest, CheckPictureLabelsCornersErrorsAndMarksOnlyTheOneBeyondTolerance) {
  const Check check = makeCheck(kOneOut);
  const std::string svg = checkPlotSvg(check.report, &check.upper_face, &check.lower_face);
  EXPECT_TRUE(wellFormedXml(svg));

  for (const char* corner : {"bottom_left", "bottom_right", "top_right", "top_left"})
    EXPECT_EQ(elementText(svg, std::string("corner-") + corner), corner);
  EXPECT_EQ(elementText(svg, "error-bottom_left"), "3.00 mm");
  EXPECT_EQ(elementText(svg, "error-bottom_right"), "4.00 mm");
  EXPECT_EQ(elementText(svg, "error-top_right"), "✗ 13.00 mm (over 10.00 mm)");
  EXPECT_EQ(elementText(svg, "error-top_left"), "1.00 mm");

  // Red and bold on the out-of-tolerance corner only.
  for (const char* corner : {"bottom_left", "bottom_right", "top_left"}) {
    const std::string tag = openTag(svg, std::string("error-") + corner);
    EXPECT_EQ(tag.find("font-weight"), std::string::npos) << tag;
    EXPECT_EQ(tag.find("#c62828"), std::string::npos) << tag;
  }
  const std::string bad = openTag(svg, "error-top_right");
  EXPECT_NE(bad.find("font-weight=\"bold\""), std::string::npos) << bad;
  EXPECT_NE(bad.find("fill=\"#c62828\""), std::string::npos) << bad;
  EXPECT_NE(openTag(svg, "vector-top_right").find("arrow-bad"), std::string::npos);
  EXPECT_EQ(openTag(svg, "vector-bottom_left").find("arrow-bad"), std::string::npos);
  // top_left moved only in z: no plan vector to draw.
  EXPECT_EQ(svg.find("id=\"vector-top_left\""), std::string::npos);

  EXPECT_EQ(elementText(svg, "exaggeration"), "error vectors × 20 (outlines true to scale)");
  EXPECT_EQ(elementText(svg, "verdict"), "FAIL: out of tolerance ✗");
  EXPECT_NE(svg.find("id=\"scale-bar\""), std::string::npos);
  EXPECT_NE(svg.find("id=\"outline-upper\""), std::string::npos);
  EXPECT_NE(svg.find("id=\"outline-lower\""), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray=\"7 4\""), std::string::npos);  // N+1 dashed
  // The plan frame's axes are drawn, x named as the longer side.
  EXPECT_EQ(elementText(svg, "axis-x"), "x (longer side)");
  EXPECT_EQ(elementText(svg, "axis-y"), "y");
}

TEST(PlotTest, CheckTitleBlockNamesTowerSegmentsDateAndToleranceEscaped) {
  const Check check = makeCheck(kOneOut);
  const std::string svg = checkPlotSvg(check.report, &check.upper_face, &check.lower_face);
  EXPECT_EQ(elementText(svg, "title"), "Assembly check 7 · tower &lt;T&amp;1&gt;");
  EXPECT_EQ(svg.find("<T&1>"), std::string::npos);
  const std::string segments = elementText(svg, "title-segments");
  EXPECT_NE(segments.find("segment N: S13 (order 13, scan 3), upper face"), std::string::npos)
      << segments;
  EXPECT_NE(segments.find("segment N+1: S14 (order 14, scan 4), lower face"), std::string::npos)
      << segments;
  const std::string figures = elementText(svg, "title-figures");
  EXPECT_NE(figures.find("date 2026-12-12T10:00:00.000Z"), std::string::npos) << figures;
  EXPECT_NE(figures.find("tolerance 10.00 mm"), std::string::npos) << figures;
  EXPECT_NE(figures.find("max error 13.00 mm"), std::string::npos) << figures;
  EXPECT_NE(elementText(svg, "frame").find("segment N&apos;s upper face"), std::string::npos);
}

TEST(PlotTest, CheckWithinToleranceHasNoMarkedCornerAndTheCliFieldsSuffice) {
  const std::array<Eigen::Vector3d, 4> small = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 2, 0),
                                                Eigen::Vector3d(-1, -1, 0),
                                                Eigen::Vector3d(0.5, 0, 0)};
  Check check = makeCheck(small);
  // The CLI's document: no id, segments or date; the scans are file paths.
  for (const char* key : {"id", "segments", "created_at"}) check.report.erase(key);
  check.report["upper"]["scan"] = "pair/upper.ply";
  check.report["lower"]["scan"] = "pair/lower.ply";
  const std::string svg = checkPlotSvg(check.report, nullptr, nullptr);
  EXPECT_TRUE(wellFormedXml(svg));
  EXPECT_EQ(elementText(svg, "verdict"), "PASS: within tolerance");
  EXPECT_EQ(elementText(svg, "title"), "Assembly check");
  EXPECT_NE(elementText(svg, "title-segments").find("segment N: pair/upper.ply"),
            std::string::npos);
  EXPECT_EQ(elementText(svg, "title-figures").find("date"), std::string::npos);
  EXPECT_EQ(elementText(svg, "error-top_right"), "1.41 mm");
  EXPECT_EQ(svg.find("✗ "), std::string::npos);
  // 2 mm largest plan error: 315 wanted, so × 200.
  EXPECT_EQ(elementText(svg, "exaggeration"), "error vectors × 200 (outlines true to scale)");
}

// The site check of kOneOut as if seated: a placement with a lean and a turn, and a gap map
// along N's bottom plate, 0.0 to 1.9 mm across x, the cells of every fifth column too
// uncertain for a verdict.
json seatedReport(const Check& check) {
  json report = check.report;
  json& placement = report["placement"];
  placement["mode"] = "seated";
  placement["rule"] = "least_squares_corners";
  placement["lean_mrad"] = 0.125;
  placement["lean_mm_at_top"] = 0.75;
  placement["lean_height_mm"] = 6000.0;
  placement["lean_height_measured"] = true;
  placement["twist_deg"] = 0.0125;
  placement["orientation"]["chosen_deg"] = 180.0;
  placement["orientation"]["margin"] = nullptr;
  placement["orientation"]["ambiguous"] = true;
  placement["orientation"]["hint_used"] = true;
  json cells = json::array();
  std::size_t with_verdict = 0;
  std::size_t in_contact = 0;
  for (int ix = 0; ix < 20; ++ix) {
    for (int iy = 0; iy < 3; ++iy) {
      const double gap = 0.1 * ix;
      const bool verdict = ix % 5 != 4;
      with_verdict += verdict ? 1 : 0;
      in_contact += verdict && gap <= 0.5 ? 1 : 0;
      cells.push_back({ix, iy, 100.0 * ix + 50.0, 100.0 * iy + 50.0, gap, verdict ? 0.05 : 0.4,
                       verdict ? json(gap <= 0.5) : json(nullptr)});
    }
  }
  json& joint = report["joint"];
  joint["contact_gap_mm"] = 0.5;
  joint["gap_map"] = {{"cell_mm", 100.0}, {"cells", cells}};
  joint["cells_with_verdict"] = with_verdict;
  joint["cells_in_contact"] = in_contact;
  joint["contact_ratio"] = static_cast<double>(in_contact) / static_cast<double>(with_verdict);
  return report;
}

TEST(PlotTest, SeatedCheckDrawsTheGapMapItsScaleTheSeatedErrorsAndTheLean) {
  const Check check = makeCheck(kOneOut);
  const json report = seatedReport(check);
  const std::string svg = checkPlotSvg(report, &check.upper_face, &check.lower_face);
  EXPECT_TRUE(wellFormedXml(svg));

  // 48 cells with a verdict over 8 even colour steps from 0 to 1.9 mm; the 12 cells
  // of columns 4, 9, 14 and 19 hatched.
  ASSERT_NE(svg.find("id=\"gap-map\""), std::string::npos);
  std::size_t coloured = 0;
  for (int step = 0; step < 8; ++step) {
    const std::string tag = openTag(svg, "gap-step-" + std::to_string(step));
    if (tag.empty()) continue;
    const std::size_t at = tag.find("data-cells=\"");
    ASSERT_NE(at, std::string::npos) << tag;
    coloured += std::stoul(tag.substr(at + 12));
  }
  EXPECT_EQ(coloured, 48U);
  const std::string first = openTag(svg, "gap-step-0");
  EXPECT_NE(first.find("data-min-mm=\"0.000\""), std::string::npos) << first;
  EXPECT_NE(first.find("data-max-mm=\"" + fixed(0.1 * 19 / 8, 3) + "\""), std::string::npos)
      << first;
  const std::string hatched = openTag(svg, "gap-no-verdict");
  EXPECT_NE(hatched.find("url(#gap-hatch)"), std::string::npos) << hatched;
  EXPECT_NE(hatched.find("data-cells=\"12\""), std::string::npos) << hatched;
  EXPECT_NE(svg.find("id=\"gap-hatch\""), std::string::npos);

  // The scale reads in mm from the map's least to its largest gap, g marked on it.
  ASSERT_NE(svg.find("id=\"gap-scale\""), std::string::npos);
  EXPECT_EQ(elementText(svg, "gap-scale-tick-0"), "0.00");
  EXPECT_EQ(elementText(svg, "gap-scale-tick-4"), "0.95");
  EXPECT_EQ(elementText(svg, "gap-scale-tick-8"), "1.90");
  EXPECT_NE(svg.find("id=\"gap-scale-g\""), std::string::npos);
  EXPECT_NE(elementText(svg, "gap-scale-no-verdict").find("no contact verdict"), std::string::npos);
  // Columns 0-3 and 5 of 16 verdict columns are in contact: 15 of 48 cells.
  EXPECT_EQ(elementText(svg, "contact-ratio"), "contact at gap ≤ 0.50 mm: 31.2 % of 48 cells");

  EXPECT_EQ(elementText(svg, "title-lean"),
            "lean 0.125 mrad (0.75 mm at N+1&apos;s top, 6000 mm up) · twist 0.0125°");
  const std::string placed = elementText(svg, "title-placement");
  EXPECT_NE(placed.find("seated, rule least_squares_corners"), std::string::npos) << placed;
  EXPECT_NE(placed.find("180°"), std::string::npos) << placed;
  EXPECT_NE(placed.find("AMBIGUOUS"), std::string::npos) << placed;
  for (const json& pair : report["pairs"]) {
    const std::string corner = pair["corner"].get<std::string>();
    EXPECT_EQ(elementText(svg, "seated-" + corner),
              "in-plane " + fixed(pair["in_plane_mm"].get<double>(), 2) + " mm · gap " +
                  fixed(pair["gap_mm"].get<double>(), 2) + " mm");
  }
}

TEST(PlotTest, SiteCheckHasNoGapMapScaleOrLean) {
  const Check check = makeCheck(kOneOut);
  ASSERT_EQ(check.report["placement"]["mode"], "site");
  const std::string svg = checkPlotSvg(check.report, &check.upper_face, &check.lower_face);
  for (const char* id : {"gap-map", "gap-scale", "gap-hatch", "title-lean", "title-placement",
                         "contact-ratio", "seated-top_right"})
    EXPECT_EQ(svg.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
  EXPECT_NE(elementText(svg, "frame").find("N+1 projected onto it"), std::string::npos);
}

TEST(PlotTest, CheckPictureRefusesAnotherDocument) {
  EXPECT_THROW((void)checkPlotSvg(json{{"state", "pending"}}, nullptr, nullptr), engine::Error);
  Check check = makeCheck(kOneOut);
  check.report["pairs"][2]["corner"] = "middle";
  EXPECT_THROW((void)checkPlotSvg(check.report, nullptr, nullptr), engine::Error);
}

TEST(PlotTest, FacePictureDrawsSampledPointsRingsAndLabelledCorners) {
  const engine::FaceAnalysis face = section(engine::FaceSide::Upper, kNoMoves);
  std::vector<float> xy;
  for (int i = 0; i < 1000; ++i) {
    xy.push_back(static_cast<float>(50 + (i % 50) * 250));
    xy.push_back(static_cast<float>(50 + (i / 50) * 400));
  }
  const FacePlotCaption caption{"tower <T&1>, segment S13, scan 3", "2026-12-12"};
  const std::string svg = facePlotSvg(face, xy, caption);
  EXPECT_TRUE(wellFormedXml(svg));
  EXPECT_EQ(elementText(svg, "title"),
            "Upper end face · tower &lt;T&amp;1&gt;, segment S13, scan 3");
  EXPECT_EQ(svg.find("<T&1>"), std::string::npos);
  const std::string points = elementText(svg, "title-points");
  EXPECT_NE(points.find("date 2026-12-12"), std::string::npos) << points;
  EXPECT_NE(points.find("50000 face points (1000 drawn"), std::string::npos) << points;
  EXPECT_NE(elementText(svg, "title-contour").find("2 rings (1 inner)"), std::string::npos);
  for (const char* corner : {"bottom_left", "bottom_right", "top_right", "top_left"})
    EXPECT_EQ(elementText(svg, std::string("corner-") + corner), corner);
  // Every sample point lands on its own pixel at this scale: 1000 dots.
  const std::string dots = openTag(svg, "points");
  std::size_t count = 0;
  for (std::size_t at = dots.find("h0"); at != std::string::npos; at = dots.find("h0", at + 1))
    ++count;
  EXPECT_EQ(count, 1000u);
  EXPECT_NE(openTag(svg, "rings-inner").find(" d=\"M"), std::string::npos);
  EXPECT_NE(openTag(svg, "rings-outer").find(" d=\"M"), std::string::npos);
  EXPECT_NE(svg.find("id=\"scale-bar\""), std::string::npos);
  EXPECT_EQ(elementText(svg, "axis-x"), "x (longer side)");
}

TEST(PlotTest, FacePictureWithoutStoredPointsSaysSo) {
  const FacePlotCaption caption{"lower.ply", ""};
  const std::string svg = facePlotSvg(section(engine::FaceSide::Lower, kNoMoves), {}, caption);
  EXPECT_TRUE(wellFormedXml(svg));
  EXPECT_NE(elementText(svg, "title").find("Lower end face · lower.ply"), std::string::npos);
  EXPECT_NE(elementText(svg, "title-points").find("not stored"), std::string::npos);
  EXPECT_EQ(elementText(svg, "title-points").find("date"), std::string::npos);
}

TEST(PlotTest, XmlEscapeEscapesMarkupAndReplacesBytesXmlForbids) {
  EXPECT_EQ(xmlEscape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&apos;");
  EXPECT_EQ(xmlEscape("S13 · Ü"), "S13 · Ü");
  EXPECT_EQ(xmlEscape(std::string("a\x01"
                                  "b")),
            "a\xEF\xBF\xBD"
            "b");
  EXPECT_EQ(xmlEscape("\xC3"), "\xEF\xBF\xBD");                  // truncated sequence
  EXPECT_EQ(xmlEscape("\xC0\xAF"), "\xEF\xBF\xBD\xEF\xBF\xBD");  // overlong '/'
  EXPECT_EQ(xmlEscape("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // surrogate
  EXPECT_TRUE(
      wellFormedXml("<a t=\"" + xmlEscape("\x02<&\"\xFF") + "\">" + xmlEscape("]]> & <") + "</a>"));
  EXPECT_EQ(fixed(-0.04, 1), "0.0");
  EXPECT_EQ(fixed(-1.25, 1), "-1.2");
}

TEST(PlotTest, TheWellFormednessCheckCatchesBrokenDocuments) {
  EXPECT_FALSE(wellFormedXml("<a><b></a></b>"));
  EXPECT_FALSE(wellFormedXml("<a x=1/>"));
  EXPECT_FALSE(wellFormedXml("<a>&nope;</a>"));
  EXPECT_FALSE(wellFormedXml("<a>x & y</a>"));
  EXPECT_FALSE(wellFormedXml("<a/><b/>"));
  EXPECT_FALSE(wellFormedXml("<a>"));
  EXPECT_TRUE(wellFormedXml("<?xml version=\"1.0\"?>\n<a x=\"1\"><b/>t&amp;&#215;</a>\n"));
}

}  // namespace
}  // namespace towerscan::api
