#include "service/ReportJson.h"

#include "service/AnalysisParamTable.h"
#include "service/JsonVectors.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string_view>
#include <utility>

namespace towerscan::service {
namespace {

using nlohmann::json;

std::string_view sideName(engine::FaceSide side) {
  return side == engine::FaceSide::Upper ? "upper" : "lower";
}

std::string_view contourName(engine::ContourMethod m) {
  switch (m) {
    case engine::ContourMethod::MultiscaleAlpha:
      return "multiscale";
    case engine::ContourMethod::Alpha:
      return "alpha";
    case engine::ContourMethod::Raster:
      return "raster";
  }
  return "?";
}

// Compact rows: a dense face holds thousands of cells.
json heightGridJson(const engine::HeightGrid& grid) {
  json cells = json::array();
  for (const auto& c : grid.cells) {
    cells.push_back(
        {c.ix, c.iy, c.count, c.mean_mm, c.std_mm, c.centroid_mm.x(), c.centroid_mm.y()});
  }
  return {{"cell_mm", grid.cell_mm},
          {"columns", {"ix", "iy", "count", "mean_mm", "std_mm", "x_mm", "y_mm"}},
          {"cells", cells}};
}

engine::HeightGrid heightGridFromJson(const json& doc) {
  engine::HeightGrid grid;
  grid.cell_mm = doc.at("cell_mm").get<double>();
  for (const json& row : doc.at("cells")) {
    if (!row.is_array() || row.size() != 7)
      throw engine::Error("report", "a height cell has 7 numbers");
    engine::HeightCell c;
    c.ix = row[0].get<std::int32_t>();
    c.iy = row[1].get<std::int32_t>();
    c.count = row[2].get<std::uint32_t>();
    c.mean_mm = row[3].get<double>();
    c.std_mm = row[4].get<double>();
    c.centroid_mm = {row[5].get<double>(), row[6].get<double>()};
    grid.cells.push_back(c);
  }
  const auto before = [](const engine::HeightCell& a, const engine::HeightCell& b) {
    return a.iy < b.iy || (a.iy == b.iy && a.ix < b.ix);
  };
  if (!std::is_sorted(grid.cells.begin(), grid.cells.end(), before))
    throw engine::Error("report", "height cells must be sorted by (iy, ix)");
  return grid;
}

json finite(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

std::string_view modeName(engine::PlacementMode m) {
  return m == engine::PlacementMode::Seated ? "seated" : "site";
}

std::string_view ruleName(engine::SeatingRule r) {
  switch (r) {
    case engine::SeatingRule::LeastSquaresCorners:
      return "least_squares_corners";
    case engine::SeatingRule::CentroidLongSides:
      return "centroid_long_sides";
    case engine::SeatingRule::MinimaxCorners:
      return "minimax_corners";
  }
  return "?";
}

json placementJson(const engine::Placement& p) {
  json matrix = json::array();
  for (Eigen::Index r = 0; r < 4; ++r) {
    matrix.push_back({p.transform(r, 0), p.transform(r, 1), p.transform(r, 2), p.transform(r, 3)});
  }
  json candidates = json::array();
  for (const auto& c : p.orientation.candidates) {
    candidates.push_back({{"turn_deg", c.turn_deg},
                          {"score", c.score},
                          {"score_sigma", c.score_sigma},
                          {"corner_rms_mm", c.corner_rms_mm}});
  }
  return {
      {"mode", modeName(p.mode)},
      {"rule", p.mode == engine::PlacementMode::Seated ? json(ruleName(p.rule)) : json(nullptr)},
      {"transform_4x4", matrix},
      {"rotation_deg", p.rotation_deg},
      {"translation_mm", vec(p.translation_mm)},
      {"lean_mrad", p.lean_mrad},
      {"lean_mm_at_top", p.lean_mm_at_top},
      {"lean_height_mm", p.lean_height_mm},
      {"lean_height_measured", p.lean_height_measured},
      {"twist_deg", p.twist_deg},
      {"orientation",
       {{"chosen_deg", p.orientation.chosen_deg},
        {"margin", finite(p.orientation.margin)},
        {"ambiguous", p.orientation.ambiguous},
        {"hint_used", p.orientation.hint_used},
        {"candidates", candidates}}}};
}

json faceQualityJson(const engine::FaceQuality& q) {
  return {{"cells", q.cells},
          {"flatness_rms_mm", q.flatness_rms_mm},
          {"flatness_peak_to_valley_mm", q.flatness_peak_to_valley_mm},
          {"median_cell_uncertainty_mm", finite(q.median_cell_uncertainty_mm)},
          {"max_cell_uncertainty_mm", finite(q.max_cell_uncertainty_mm)},
          {"perpendicularity_mrad", q.perpendicularity_mrad},
          {"perpendicularity_mm", q.perpendicularity_mm}};
}

const char* restName(engine::RestKind kind) {
  switch (kind) {
    case engine::RestKind::PlaneOnPlane:
      return "plane_on_plane";
    case engine::RestKind::Facet:
      return "facet";
    case engine::RestKind::None:
      break;
  }
  return "none";
}

json jointJson(const engine::JointGeometry& j, double cell_mm) {
  json cells = json::array();
  for (const auto& g : j.gap_map) {
    cells.push_back({g.ix, g.iy, g.plan_mm.x(), g.plan_mm.y(), g.gap_mm, finite(g.uncertainty_mm),
                     g.has_verdict ? json(g.in_contact) : json(nullptr)});
  }
  return {{"upper", faceQualityJson(j.upper)},
          {"lower", faceQualityJson(j.lower)},
          {"wedge_mrad", j.wedge_mrad},
          {"rest", {{"kind", restName(j.rest)}, {"depth_sigmas", finite(j.rest_depth_sigmas)}}},
          {"field_model",
           {{"degree", j.field_model.degree},
            {"scatter_mm", j.field_model.scatter_mm},
            {"cells_fitted", j.field_model.cells_fitted},
            {"cells_as_measured", j.field_model.cells_as_measured}}},
          {"contact_gap_mm", j.contact_gap_mm},
          {"contact_ratio", j.cells_with_verdict > 0 ? json(j.contact_ratio) : json(nullptr)},
          {"cells_in_contact", j.cells_in_contact},
          {"cells_with_verdict", j.cells_with_verdict},
          {"cells_without_verdict", j.cells_without_verdict},
          {"min_gap_mm", j.gap_map.empty() ? json(nullptr) : json(j.min_gap_mm)},
          {"max_gap_mm", j.gap_map.empty() ? json(nullptr) : json(j.max_gap_mm)},
          {"gap_map",
           {{"cell_mm", cell_mm},
            {"columns", {"ix", "iy", "x_mm", "y_mm", "gap_mm", "uncertainty_mm", "contact"}},
            {"cells", cells}}}};
}

json faceJson(const engine::FaceAnalysis& face, bool with_rings) {
  json corners = json::object();
  json details = json::object();
  for (const engine::CornerName name : engine::kCornerNames) {
    const auto& c = face.corners[static_cast<std::size_t>(name)];
    const std::string label(engine::cornerLabel(name));
    corners[label] = vec(c.position_mm);
    details[label] = {{"plan_mm", vec(c.plan_mm)}, {"uncertainty_mm", c.uncertainty_mm}};
  }
  json contour = {{"method", face.contour_method},
                  {"boundary_points", face.boundary_points},
                  {"outer_length_mm", face.outer_length_mm},
                  {"rings", face.rings.size()}};
  json doc = {{"side", sideName(face.side)},
              {"plane",
               {{"normal", vec(face.plane.normal)},
                {"point_mm", vec(face.plane.point_mm)},
                {"rms_mm", face.plane.rms_mm},
                {"inliers", face.plane.inliers}}},
              {"frame",
               {{"origin_mm", vec(face.frame.origin_mm)},
                {"x_axis", vec(face.frame.x_axis)},
                {"y_axis", vec(face.frame.y_axis)},
                {"z_axis", vec(face.frame.z_axis)}}},
              {"face_points", face.face_points},
              {"contour", contour},
              {"length_mm", face.length_mm},
              {"width_mm", face.width_mm},
              {"corner_method", face.corner_method},
              {"corners", corners},
              {"corner_details", details},
              {"warnings", face.warnings}};
  if (with_rings) {
    doc["contour"]["ring_vertices_mm"] = contourJson(face)["rings"];
    doc["height_grid"] = heightGridJson(face.height_grid);
  }
  return doc;
}

void addWarnings(json& out, std::string_view prefix, const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) out.push_back(std::string(prefix) + w);
}

}  // namespace

json methodJson(const engine::AnalysisParams& params, const engine::Execution& execution) {
  json method = analysisParamValues(params);
  method["contour"] = contourName(params.contour_method);
  method["corners"] =
      params.corner_method == engine::CornerMethod::LineFit ? "linefit" : "extremum";
  method["seed"] = execution.seed;
  return method;
}

json analysisJson(const engine::ScanAnalysis& analysis, const engine::AnalysisParams& params,
                  const engine::Execution& execution) {
  json timings = json::object();
  json stages = json::array();
  for (const auto& t : analysis.timings) {
    timings[t.stage] = t.elapsed_ms;
    stages.push_back({{"stage", t.stage},
                      {"elapsed_ms", t.elapsed_ms},
                      {"points_in", t.points_in},
                      {"points_out", t.points_out},
                      {"cpu_ms", t.cpu_ms},
                      {"peak_rss_mib", t.peak_rss_mib},
                      {"points_used", t.points_used}});
  }
  json warnings = analysis.warnings;
  json doc = {{"input_points", analysis.input_points},
              {"kept_points", analysis.kept_points},
              {"removed_fraction", analysis.removed_fraction},
              {"denoise_leaf_mm", analysis.denoise_leaf_mm},
              {"axis", vec(analysis.axis)},
              {"upper", nullptr},
              {"lower", nullptr},
              {"method", methodJson(params, execution)},
              {"timings_ms", timings},
              {"stages", stages}};
  if (analysis.upper) {
    doc["upper"] = faceJson(*analysis.upper, true);
    addWarnings(warnings, "upper: ", analysis.upper->warnings);
  }
  if (analysis.lower) {
    doc["lower"] = faceJson(*analysis.lower, true);
    addWarnings(warnings, "lower: ", analysis.lower->warnings);
  }
  doc["warnings"] = warnings;
  return doc;
}

ScanSummary scanSummary(std::string scan, const engine::ScanAnalysis& analysis) {
  return {std::move(scan), analysis.timings, analysis.warnings};
}

ScanSummary scanSummaryFromJson(std::string scan, const json& analysis) {
  try {
    ScanSummary out{std::move(scan), {}, {}};
    for (const json& t : analysis.at("stages")) {
      out.timings.push_back({t.at("stage").get<std::string>(), t.at("elapsed_ms").get<double>(),
                             t.at("points_in").get<std::size_t>(),
                             t.at("points_out").get<std::size_t>(), t.value("cpu_ms", 0.0),
                             t.value("peak_rss_mib", 0.0), t.value("points_used", std::size_t{0})});
    }
    // The service keeps the reader's warnings apart; the CLI counts them as the scan's.
    if (analysis.contains("read"))
      out.warnings = analysis.at("read").at("warnings").get<std::vector<std::string>>();
    // analysisJson() lists the scan's warnings first, then each face's prefixed copies.
    const auto warnings = analysis.at("warnings").get<std::vector<std::string>>();
    std::size_t face_warnings = 0;
    for (const char* side : {"upper", "lower"}) {
      const json& face = analysis.at(side);
      if (!face.is_null()) face_warnings += face.at("warnings").size();
    }
    if (face_warnings > warnings.size())
      throw engine::Error("report", "stored analysis lists fewer warnings than its faces");
    out.warnings.insert(out.warnings.end(), warnings.begin(),
                        warnings.end() - static_cast<std::ptrdiff_t>(face_warnings));
    return out;
  } catch (const json::exception& e) {
    throw engine::Error("report", std::string("not a stored analysis: ") + e.what());
  }
}

json checkReportJson(const ScanSummary& upper_scan, const engine::FaceAnalysis& upper_of_n,
                     const ScanSummary& lower_scan, const engine::FaceAnalysis& lower_of_next,
                     const engine::AssemblyReport& report, const engine::AnalysisParams& params,
                     const engine::Execution& execution) {
  json upper = faceJson(upper_of_n, false);
  upper["scan"] = upper_scan.scan;
  json lower = faceJson(lower_of_next, false);
  lower["scan"] = lower_scan.scan;
  json pairs = json::array();
  json residuals = json::object();
  for (const engine::CornerName name : engine::kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    const auto& pair = report.pairs[c];
    const std::string label(engine::cornerLabel(pair.corner));
    pairs.push_back({{"corner", label},
                     {"lower_corner", engine::cornerLabel(pair.lower_corner)},
                     {"error_mm", pair.error_mm},
                     {"dx_mm", pair.delta_mm.x()},
                     {"dy_mm", pair.delta_mm.y()},
                     {"dz_mm", pair.delta_mm.z()},
                     {"in_plane_mm", pair.in_plane_mm},
                     {"in_plane_x_mm", pair.in_plane_xy_mm.x()},
                     {"in_plane_y_mm", pair.in_plane_xy_mm.y()},
                     {"gap_mm", pair.gap_mm}});
    residuals[label] = report.best_fit.residuals_mm[c];
  }
  json method = methodJson(params, execution);
  method["upper_corner_method"] = upper_of_n.corner_method;
  method["lower_corner_method"] = lower_of_next.corner_method;
  method["upper_contour_method"] = upper_of_n.contour_method;
  method["lower_contour_method"] = lower_of_next.contour_method;
  json timings = {{"assembly", report.elapsed_ms}};
  for (const auto& [prefix, summary] :
       {std::pair{"upper_scan", &upper_scan}, std::pair{"lower_scan", &lower_scan}}) {
    for (const auto& t : summary->timings)
      timings[std::string(prefix) + "." + t.stage] = t.elapsed_ms;
  }
  json warnings = report.warnings;
  addWarnings(warnings, "upper: ", upper_of_n.warnings);
  addWarnings(warnings, "lower: ", lower_of_next.warnings);
  // Segment N's scan need not show its lower face, nor N+1's its upper one: the check uses
  // neither, so their absence is no warning here.
  const auto unused = [](const std::vector<std::string>& all, std::string_view absent) {
    std::vector<std::string> kept;
    for (const auto& w : all) {
      if (!w.starts_with(absent)) kept.push_back(w);
    }
    return kept;
  };
  addWarnings(warnings, "upper_scan: ", unused(upper_scan.warnings, "no lower end face"));
  addWarnings(warnings, "lower_scan: ", unused(lower_scan.warnings, "no upper end face"));
  return {{"upper", upper},
          {"lower", lower},
          {"pairs", pairs},
          {"max_error_mm", report.max_error_mm},
          {"min_error_mm", report.min_error_mm},
          {"tolerance_mm", report.tolerance_mm},
          {"within_tolerance", report.within_tolerance},
          {"best_fit",
           {{"residuals_mm", residuals},
            {"rms_mm", report.best_fit.rms_mm},
            {"rotation_deg", report.best_fit.rotation_deg},
            {"translation_mm", vec(report.best_fit.translation_mm)}}},
          {"placement", placementJson(report.placement)},
          {"joint", jointJson(report.joint, upper_of_n.height_grid.cell_mm)},
          {"method", method},
          {"timings_ms", timings},
          {"warnings", warnings}};
}

engine::FaceAnalysis faceFromJson(const json& face) {
  try {
    engine::FaceAnalysis out;
    const std::string side = face.at("side").get<std::string>();
    if (side != "upper" && side != "lower")
      throw engine::Error("report", "side must be upper or lower");
    out.side = side == "upper" ? engine::FaceSide::Upper : engine::FaceSide::Lower;
    const json& plane = face.at("plane");
    out.plane.normal = vec3(plane.at("normal"));
    out.plane.point_mm = vec3(plane.at("point_mm"));
    out.plane.rms_mm = plane.at("rms_mm").get<double>();
    out.plane.inliers = plane.at("inliers").get<std::size_t>();
    const json& frame = face.at("frame");
    out.frame.origin_mm = vec3(frame.at("origin_mm"));
    out.frame.x_axis = vec3(frame.at("x_axis"));
    out.frame.y_axis = vec3(frame.at("y_axis"));
    out.frame.z_axis = vec3(frame.at("z_axis"));
    out.face_points = face.at("face_points").get<std::size_t>();
    const json& contour = face.at("contour");
    out.contour_method = contour.at("method").get<std::string>();
    out.boundary_points = contour.at("boundary_points").get<std::size_t>();
    out.outer_length_mm = contour.at("outer_length_mm").get<double>();
    if (contour.contains("ring_vertices_mm")) {
      for (const json& r : contour.at("ring_vertices_mm")) {
        engine::Ring ring;
        ring.is_outer = r.at("outer").get<bool>();
        for (const json& v : r.at("vertices_mm")) ring.vertices_mm.push_back(vec2(v));
        out.rings.push_back(std::move(ring));
      }
    }
    out.length_mm = face.at("length_mm").get<double>();
    out.width_mm = face.at("width_mm").get<double>();
    out.corner_method = face.at("corner_method").get<std::string>();
    const json& corners = face.at("corners");
    const json& details = face.at("corner_details");
    for (const engine::CornerName name : engine::kCornerNames) {
      const std::string label(engine::cornerLabel(name));
      auto& c = out.corners[static_cast<std::size_t>(name)];
      c.position_mm = vec3(corners.at(label));
      c.plan_mm = vec2(details.at(label).at("plan_mm"));
      c.uncertainty_mm = details.at(label).at("uncertainty_mm").get<double>();
    }
    out.warnings = face.at("warnings").get<std::vector<std::string>>();
    // Analyses stored before the grids were kept have none; the check then says so.
    if (face.contains("height_grid")) out.height_grid = heightGridFromJson(face.at("height_grid"));
    return out;
  } catch (const json::exception& e) {
    throw engine::Error("report", std::string("not a stored face: ") + e.what());
  }
}

json contourJson(const engine::FaceAnalysis& face) {
  json rings = json::array();
  std::size_t vertices = 0;
  for (const auto& ring : face.rings) {
    json pts = json::array();
    for (const auto& v : ring.vertices_mm) pts.push_back(vec(v));
    vertices += ring.vertices_mm.size();
    rings.push_back({{"outer", ring.is_outer},
                     {"area_mm2", std::abs(engine::signedArea(ring))},
                     {"length_mm", engine::perimeter(ring)},
                     {"vertices_mm", pts}});
  }
  return {{"side", sideName(face.side)},
          {"method", face.contour_method},
          {"frame",
           {{"origin_mm", vec(face.frame.origin_mm)},
            {"x_axis", vec(face.frame.x_axis)},
            {"y_axis", vec(face.frame.y_axis)},
            {"z_axis", vec(face.frame.z_axis)}}},
          {"boundary_points", face.boundary_points},
          {"vertices", vertices},
          {"outer_length_mm", face.outer_length_mm},
          {"rings", rings}};
}

}  // namespace towerscan::service
