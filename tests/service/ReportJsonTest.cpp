#include "service/ReportJson.h"

#include "service/StoredAnalysis.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace towerscan::service {
namespace {

engine::FaceAnalysis sampleFace(engine::FaceSide side, double shift_mm) {
  engine::FaceAnalysis face;
  face.side = side;
  face.plane.normal = Eigen::Vector3d(0.01, 0.0, 1.0).normalized();
  face.plane.point_mm = {2.5e6, 1.1e6, 3e4 + shift_mm};
  face.plane.rms_mm = 0.7;
  face.plane.inliers = 12345;
  face.frame.origin_mm = face.plane.point_mm;
  face.face_points = 12000;
  face.contour_method = "multiscale_alpha(5,10,20)";
  face.rings = {engine::Ring{{{-6300, -4200}, {6300, -4200}, {6300, 4200}, {-6300, 4200}}, true},
                engine::Ring{{{-100, -100}, {-100, 100}, {100, 100}, {100, -100}}, false}};
  face.boundary_points = 4321;
  face.outer_length_mm = 42000.0;
  face.length_mm = 12600.0;
  face.width_mm = 8400.0;
  face.corner_method = "linefit(walls+boundary)";
  for (std::size_t c = 0; c < 4; ++c) {
    face.corners[c].plan_mm = face.rings[0].vertices_mm[c];
    face.corners[c].position_mm =
        face.frame.toScan(face.corners[c].plan_mm) + Eigen::Vector3d(0.0, 0.0, 0.125 * double(c));
    face.corners[c].uncertainty_mm = 0.1 * double(c + 1);
  }
  face.warnings = {"a warning"};
  // A height grid along the plate ring (every 20 mm, a gentle wave of heights).
  std::vector<Eigen::Vector2d> plan;
  std::vector<double> heights;
  for (double t = 0.0; t < 42000.0; t += 20.0) {
    const double u = std::fmod(t, 21000.0);
    const double sign = t < 21000.0 ? -1.0 : 1.0;
    plan.push_back(u < 12600.0 ? Eigen::Vector2d(sign * (u - 6300.0), sign * 4170.0)
                               : Eigen::Vector2d(-sign * 6270.0, sign * (u - 12600.0 - 4200.0)));
    heights.push_back(0.2 * std::sin(t / 700.0) + shift_mm * 0.01);
  }
  face.height_grid = engine::buildHeightGrid(plan, heights, 100.0);
  return face;
}

TEST(ReportJson, FaceRoundTripsThroughAnalysisJson) {
  engine::ScanAnalysis analysis;
  analysis.input_points = 1000000;
  analysis.kept_points = 900000;
  analysis.upper = sampleFace(engine::FaceSide::Upper, 0.0);
  analysis.timings = {{"preprocess", 12.5, 1000000, 900000}};
  const nlohmann::json doc = analysisJson(analysis, {}, {});
  EXPECT_TRUE(doc["lower"].is_null());
  EXPECT_DOUBLE_EQ(doc["timings_ms"]["preprocess"].get<double>(), 12.5);
  EXPECT_EQ(doc["method"]["contour"], "multiscale");
  EXPECT_EQ(doc["warnings"][0], "upper: a warning");

  // Through text too, as the service stores it.
  const engine::FaceAnalysis back = faceFromJson(nlohmann::json::parse(doc["upper"].dump()));
  const engine::FaceAnalysis& face = *analysis.upper;
  EXPECT_EQ(back.side, face.side);
  EXPECT_LT((back.plane.normal - face.plane.normal).norm(), 1e-12);
  EXPECT_LT((back.plane.point_mm - face.plane.point_mm).norm(), 1e-9);
  EXPECT_EQ(back.plane.inliers, face.plane.inliers);
  EXPECT_EQ(back.face_points, face.face_points);
  EXPECT_EQ(back.contour_method, face.contour_method);
  ASSERT_EQ(back.rings.size(), 2U);
  EXPECT_FALSE(back.rings[1].is_outer);
  EXPECT_EQ(back.rings[1].vertices_mm, face.rings[1].vertices_mm);
  EXPECT_EQ(back.boundary_points, face.boundary_points);
  EXPECT_DOUBLE_EQ(back.length_mm, face.length_mm);
  EXPECT_DOUBLE_EQ(back.width_mm, face.width_mm);
  EXPECT_EQ(back.corner_method, face.corner_method);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_LT((back.corners[c].position_mm - face.corners[c].position_mm).norm(), 1e-9);
    EXPECT_EQ(back.corners[c].plan_mm, face.corners[c].plan_mm);
    EXPECT_DOUBLE_EQ(back.corners[c].uncertainty_mm, face.corners[c].uncertainty_mm);
  }
  EXPECT_EQ(back.warnings, face.warnings);
  ASSERT_EQ(back.height_grid.cells.size(), face.height_grid.cells.size());
  EXPECT_DOUBLE_EQ(back.height_grid.cell_mm, 100.0);
  for (std::size_t i = 0; i < face.height_grid.cells.size(); ++i) {
    const auto& a = back.height_grid.cells[i];
    const auto& b = face.height_grid.cells[i];
    EXPECT_EQ(a.ix, b.ix);
    EXPECT_EQ(a.iy, b.iy);
    EXPECT_EQ(a.count, b.count);
    EXPECT_DOUBLE_EQ(a.mean_mm, b.mean_mm);
    EXPECT_DOUBLE_EQ(a.std_mm, b.std_mm);
    EXPECT_EQ(a.centroid_mm, b.centroid_mm);
  }
  // A stored grid out of order is refused, not used.
  nlohmann::json broken = doc["upper"];
  std::swap(broken["height_grid"]["cells"][0], broken["height_grid"]["cells"][1]);
  EXPECT_THROW((void)faceFromJson(broken), engine::Error);
}

TEST(ReportJson, CheckReportJsonHasTheIssueShape) {
  const engine::FaceAnalysis upper = sampleFace(engine::FaceSide::Upper, 0.0);
  engine::FaceAnalysis lower = sampleFace(engine::FaceSide::Lower, 0.0);
  lower.corners[0].position_mm += Eigen::Vector3d(30.0, 40.0, 0.0);
  // One frame for both faces: compared as they lie.
  engine::AssemblyParams site;
  site.mode = engine::PlacementMode::Site;
  const engine::AssemblyReport report = engine::checkAssembly(upper, lower, site);
  const ScanSummary n{"n.ply", {{"faces", 3.5, 100, 90}}, {"few outer walls"}};
  const nlohmann::json doc = checkReportJson(n, upper, {"n1.ply", {}, {}}, lower, report, {}, {});
  EXPECT_EQ(doc["upper"]["scan"], "n.ply");
  EXPECT_EQ(doc["lower"]["scan"], "n1.ply");
  ASSERT_EQ(doc["upper"]["corners"]["bottom_left"].size(), 3U);
  EXPECT_DOUBLE_EQ(doc["upper"]["corners"]["top_left"][1].get<double>(),
                   upper.corners[3].position_mm.y());
  ASSERT_EQ(doc["pairs"].size(), 4U);
  EXPECT_EQ(doc["pairs"][0]["corner"], "bottom_left");
  EXPECT_NEAR(doc["pairs"][0]["error_mm"].get<double>(), 50.0, 1e-9);
  EXPECT_NEAR(doc["pairs"][0]["dx_mm"].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(doc["pairs"][0]["dy_mm"].get<double>(), 40.0, 1e-9);
  EXPECT_NEAR(doc["max_error_mm"].get<double>(), 50.0, 1e-9);
  EXPECT_DOUBLE_EQ(doc["tolerance_mm"].get<double>(), 10.0);
  EXPECT_FALSE(doc["within_tolerance"].get<bool>());
  EXPECT_TRUE(doc["best_fit"]["residuals_mm"].contains("top_right"));
  EXPECT_EQ(doc["best_fit"]["translation_mm"].size(), 3U);
  EXPECT_TRUE(doc["best_fit"]["rotation_deg"].is_number());
  EXPECT_EQ(doc["pairs"][0]["lower_corner"], "bottom_left");
  EXPECT_NEAR(std::hypot(doc["pairs"][0]["in_plane_mm"].get<double>(),
                         doc["pairs"][0]["gap_mm"].get<double>()),
              50.0, 1e-9);
  EXPECT_NEAR(doc["pairs"][0]["in_plane_x_mm"].get<double>(), report.pairs[0].in_plane_xy_mm.x(),
              1e-12);
  const auto& placement = doc["placement"];
  EXPECT_EQ(placement["mode"], "site");
  ASSERT_EQ(placement["transform_4x4"].size(), 4U);
  EXPECT_DOUBLE_EQ(placement["transform_4x4"][3][3].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(placement["transform_4x4"][0][0].get<double>(), 1.0);
  for (const char* key : {"rotation_deg", "lean_mrad", "lean_mm_at_top", "twist_deg"})
    EXPECT_TRUE(placement[key].is_number()) << key;
  EXPECT_TRUE(placement["orientation"]["margin"].is_null());
  EXPECT_FALSE(placement["orientation"]["ambiguous"].get<bool>());
  const auto& joint = doc["joint"];
  EXPECT_DOUBLE_EQ(joint["contact_gap_mm"].get<double>(), 0.5);
  EXPECT_EQ(joint["gap_map"]["columns"].size(), 7U);
  EXPECT_FALSE(joint["gap_map"]["cells"].empty());
  EXPECT_TRUE(joint["upper"]["perpendicularity_mrad"].is_number());
  // Site mode: N+1 is not rested on the field.
  EXPECT_EQ(joint["rest"]["kind"], "none");
  EXPECT_DOUBLE_EQ(joint["rest"]["depth_sigmas"].get<double>(), 0.0);
  EXPECT_TRUE(joint["field_model"]["degree"].is_number_integer());
  EXPECT_GE(joint["field_model"]["cells_fitted"].get<std::size_t>(),
            joint["field_model"]["cells_as_measured"].get<std::size_t>());
  // The sample plane leans 0.01 against the frame z (the axis).
  EXPECT_NEAR(joint["upper"]["perpendicularity_mrad"].get<double>(), std::atan(0.01) * 1e3, 1e-9);
  EXPECT_EQ(doc["method"]["corners"], "linefit");
  EXPECT_DOUBLE_EQ(doc["method"]["line_fit"]["band_far_mm"].get<double>(), 300.0);
  EXPECT_TRUE(doc["timings_ms"].contains("assembly"));
  EXPECT_DOUBLE_EQ(doc["timings_ms"]["upper_scan.faces"].get<double>(), 3.5);
  // The check's own warnings come first, then the faces', then the scans'.
  const std::size_t own = report.warnings.size();
  ASSERT_EQ(doc["warnings"].size(), own + 3U);
  for (std::size_t i = 0; i < own; ++i)
    EXPECT_EQ(doc["warnings"][i].get<std::string>().rfind("assembly: ", 0), 0U);
  EXPECT_EQ(doc["warnings"][own], "upper: a warning");
  EXPECT_EQ(doc["warnings"][own + 1], "lower: a warning");
  EXPECT_EQ(doc["warnings"][own + 2], "upper_scan: few outer walls");
}

engine::ScanAnalysis sampleAnalysis(double shift_mm) {
  engine::ScanAnalysis analysis;
  analysis.input_points = 1000000;
  analysis.kept_points = 900000;
  analysis.upper = sampleFace(engine::FaceSide::Upper, shift_mm);
  analysis.lower = sampleFace(engine::FaceSide::Lower, shift_mm - 6000.0);
  analysis.lower->warnings.push_back("another");
  analysis.timings = {{"preprocess", 12.5, 1000000, 900000}, {"faces", 1.0 / 3.0, 900000, 24000}};
  analysis.warnings = {"heavy denoising"};
  return analysis;
}

// The service's stored form: analysisJson() through text, the reader's warnings apart.
nlohmann::json stored(engine::ScanAnalysis analysis, const std::vector<std::string>& read) {
  analysis.warnings.erase(analysis.warnings.begin(),
                          analysis.warnings.begin() + static_cast<std::ptrdiff_t>(read.size()));
  nlohmann::json doc = analysisJson(analysis, {}, {});
  doc["read"] = {{"format", "ply"}, {"warnings", read}};
  return nlohmann::json::parse(doc.dump());
}

TEST(ReportJson, CheckFromStoredAnalysesEqualsTheLiveOne) {
  engine::ScanAnalysis n = sampleAnalysis(0.0);
  engine::ScanAnalysis n1 = sampleAnalysis(1.0);
  n1.upper->corners[2].position_mm += Eigen::Vector3d(1.0, -2.0, 0.5);
  n1.lower->corners[2].position_mm += Eigen::Vector3d(3.0, -4.0, 0.25);
  // As the CLI reads it: the reader's warnings first among the scan's.
  n1.warnings.insert(n1.warnings.begin(), "dropped 7 non-finite points");
  const engine::AnalysisParams params;

  const engine::AssemblyReport live_report = engine::checkAssembly(*n.upper, *n1.lower, {});
  const nlohmann::json live =
      checkReportJson(scanSummary("n.ply", n), *n.upper, scanSummary("n1.ply", n1), *n1.lower,
                      live_report, params, {});

  // As service::runCheck reads them: each stored document parsed once, as text.
  const StoredAnalysis n_stored = parseStoredAnalysis(stored(n, {}).dump(), 1);
  const StoredAnalysis n1_stored =
      parseStoredAnalysis(stored(n1, {"dropped 7 non-finite points"}).dump(), 2);
  ASSERT_TRUE(n_stored.upper && n_stored.lower && n1_stored.upper && n1_stored.lower);
  const engine::FaceAnalysis& upper = *n_stored.upper;
  const engine::FaceAnalysis& lower = *n1_stored.lower;
  engine::AssemblyReport report = engine::checkAssembly(upper, lower, {});
  report.elapsed_ms = live_report.elapsed_ms;  // a timing, not a result
  nlohmann::json service =
      checkReportJson(n_stored.summary, upper, n1_stored.summary, lower, report, params, {});

  EXPECT_EQ(service["upper"]["scan"], "1");
  EXPECT_EQ(service["lower"]["scan"], "2");
  service["upper"]["scan"] = "n.ply";
  service["lower"]["scan"] = "n1.ply";
  EXPECT_EQ(service, live) << nlohmann::json::diff(live, service).dump(1);

  EXPECT_DOUBLE_EQ(live["timings_ms"]["lower_scan.faces"].get<double>(), 1.0 / 3.0);
  EXPECT_TRUE(live["timings_ms"].contains("upper_scan.preprocess"));
  const auto warnings = live["warnings"].get<std::vector<std::string>>();
  const std::vector<std::string> expected = {"upper: a warning",
                                             "lower: a warning",
                                             "lower: another",
                                             "upper_scan: heavy denoising",
                                             "lower_scan: dropped 7 non-finite points",
                                             "lower_scan: heavy denoising"};
  std::vector<std::string> others;
  for (const auto& w : warnings)
    if (w.rfind("assembly: ", 0) != 0) others.push_back(w);
  EXPECT_EQ(others, expected);
  // Seated from the stored grids as from the live ones: the same gap map.
  EXPECT_EQ(live["placement"]["mode"], "seated");
  EXPECT_FALSE(live["joint"]["gap_map"]["cells"].empty());
}

TEST(ReportJson, StoredAnalysisWithoutItsWarningsIsAReportError) {
  nlohmann::json doc = stored(sampleAnalysis(0.0), {});
  doc["warnings"] = nlohmann::json::array({"upper: a warning"});
  try {
    (void)scanSummaryFromJson("1", doc);
    FAIL() << "expected an Error";
  } catch (const engine::Error& e) {
    EXPECT_EQ(e.stage(), "report");
  }
  doc.erase("stages");
  EXPECT_THROW((void)scanSummaryFromJson("1", doc), engine::Error);
}

TEST(ReportJson, ContourJsonListsTheRings) {
  const engine::FaceAnalysis face = sampleFace(engine::FaceSide::Lower, 0.0);
  const nlohmann::json doc = contourJson(face);
  EXPECT_EQ(doc["side"], "lower");
  ASSERT_EQ(doc["rings"].size(), 2U);
  EXPECT_TRUE(doc["rings"][0]["outer"].get<bool>());
  EXPECT_EQ(doc["rings"][0]["vertices_mm"].size(), 4U);
  EXPECT_NEAR(doc["rings"][0]["area_mm2"].get<double>(), 12600.0 * 8400.0, 1e-6);
  EXPECT_EQ(doc["vertices"], 8U);
}

TEST(ReportJson, BrokenFaceDocumentIsAReportError) {
  try {
    (void)faceFromJson(nlohmann::json{{"side", "upper"}});
    FAIL() << "expected an Error";
  } catch (const engine::Error& e) {
    EXPECT_EQ(e.stage(), "report");
  }
}

}  // namespace
}  // namespace towerscan::service
