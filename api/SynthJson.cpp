#include "api/SynthJson.h"

#include "service/JsonVectors.h"

#include <cmath>
#include <optional>
#include <string>

namespace towerscan::api {
namespace {

using nlohmann::json;
using service::vec;
using service::vec2;
using service::vec3;

json matrix(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return rows;
}

json faceJson(const engine::FaceTruth& face) {
  json corners = json::object();
  json plan = json::object();
  for (const engine::CornerName name : engine::kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    const std::string label(engine::cornerLabel(name));
    corners[label] = vec(face.corners_mm[c]);
    plan[label] = vec(face.corners_plan_mm[c]);
  }
  json outline = json::array();
  for (const auto& v : face.outline_mm) outline.push_back(vec(v));
  json outline_plan = json::array();
  for (const auto& v : face.outline_plan.vertices_mm) outline_plan.push_back(vec(v));
  return {{"side", face.side == engine::FaceSide::Upper ? "upper" : "lower"},
          {"plane", {{"normal", vec(face.plane.normal)}, {"point_mm", vec(face.plane.point_mm)}}},
          {"frame",
           {{"origin_mm", vec(face.frame.origin_mm)},
            {"x_axis", vec(face.frame.x_axis)},
            {"y_axis", vec(face.frame.y_axis)},
            {"z_axis", vec(face.frame.z_axis)}}},
          {"corners", corners},
          {"corners_plan_mm", plan},
          {"outline_mm", outline},
          {"outline_plan_mm", outline_plan},
          {"length_mm", face.length_mm},
          {"width_mm", face.width_mm},
          {"axis", vec(face.axis)},
          {"perpendicularity_mrad", face.perpendicularity_mrad},
          {"perpendicularity_mm", face.perpendicularity_mm},
          {"warp_mm", face.warp_mm},
          {"steel_area_mm2", face.steel_area_mm2}};
}

json isometry(const Eigen::Isometry3d& t) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) {
    rows.push_back(
        json::array({t.matrix()(r, 0), t.matrix()(r, 1), t.matrix()(r, 2), t.matrix()(r, 3)}));
  }
  return {{"rotation", matrix(t.linear())},
          {"translation_mm", vec(Eigen::Vector3d(t.translation()))},
          {"matrix_4x4", rows}};
}

json frameJson(const std::optional<engine::SynthFrame>& f) {
  if (!f) return nullptr;
  return {{"yaw_deg", f->yaw_deg},
          {"tilt_deg", f->tilt_deg},
          {"tilt_azimuth_deg", f->tilt_azimuth_deg},
          {"offset_mm", vec(f->offset_mm)}};
}

json seatedJson(const engine::SeatedTruth& t) {
  json corners = json::array();
  for (const auto& c : t.corners) {
    corners.push_back({{"corner", std::string(engine::cornerLabel(c.corner))},
                       {"lower_corner", std::string(engine::cornerLabel(c.lower_corner))},
                       {"error_mm", c.error_mm},
                       {"delta_mm", vec(c.delta_mm)},
                       {"in_plane_mm", vec(c.in_plane_mm)},
                       {"in_plane_error_mm", c.in_plane_error_mm},
                       {"gap_mm", c.gap_mm}});
  }
  json cells = json::array();
  for (const auto& c : t.cells) {
    cells.push_back(
        json::array({c.centre_plan_mm.x(), c.centre_plan_mm.y(), c.gap_mm, c.overlap_mm2}));
  }
  const Eigen::AngleAxisd turn(t.lower_to_upper.linear());
  return {
      {"rule",
       "faces in contact, resting on the upper hull of h_N + h_N+1 above N+1's "
       "section centroid; in-plane least-squares fit of the four corners"},
      {"lower_to_upper", isometry(t.lower_to_upper)},
      {"rotation_deg", turn.angle() * 180.0 / 3.14159265358979323846},
      {"corners", corners},
      {"max_in_plane_error_mm", t.max_in_plane_error_mm},
      {"fit_turn_deg", t.fit_turn_deg},
      {"fit_shift_mm", vec(t.fit_shift_mm)},
      {"centroid_plan_mm", vec(t.centroid_plan_mm)},
      {"rest_height_mm", t.rest_height_mm},
      {"rest_slope", vec(t.rest_slope)},
      {"rocking", t.rocking},
      {"rest_margin_mm", std::isfinite(t.rest_margin_mm) ? json(t.rest_margin_mm) : json(nullptr)},
      {"lean_mrad", t.lean_mrad},
      {"lean_mm_at_top", t.lean_mm_at_top},
      {"lean_direction_plan", vec(t.lean_direction_plan)},
      {"gap_map",
       {{"frame", "upper face plan frame"},
        {"cell_mm", t.cell_mm},
        {"columns", json::array({"x_mm", "y_mm", "gap_mm", "overlap_mm2"})},
        {"cells", cells}}},
      {"contact_gap_mm", t.contact_gap_mm},
      {"contact_ratio", t.contact_ratio},
      {"contact_ratio_cells", t.contact_ratio_cells},
      {"min_gap_mm", t.min_gap_mm},
      {"max_gap_mm", t.max_gap_mm}};
}

json scanJson(const engine::SynthScan& scan, const char* segment, const std::string& ply,
              const std::string& ptx) {
  json stations = json::array();
  for (const auto& s : scan.stations) {
    stations.push_back({{"position_mm", vec(s.position_mm)},
                        {"rotation", matrix(s.rotation)},
                        {"points", s.points},
                        {"elevated", s.elevated}});
  }
  json by_surface = json::object();
  for (std::size_t k = 0; k < engine::kSynthSurfaceCount; ++k) {
    by_surface[engine::surfaceLabel(static_cast<engine::SynthSurface>(k))] =
        scan.points_by_surface[k];
  }
  return {{"segment", segment},
          {"file", ply},
          {"ptx", ptx.empty() ? json(nullptr) : json(ptx)},
          {"points", scan.cloud.size()},
          {"points_by_surface", by_surface},
          {"stations", stations},
          {"design_to_scan", isometry(scan.design_to_scan)},
          {"lying", scan.lying},
          {"face", faceJson(scan.face)}};
}

json paramsJson(const engine::SynthParams& p) {
  return {{"points", p.points},
          {"seed", p.seed},
          {"length_mm", p.length_mm},
          {"width_mm", p.width_mm},
          {"height_mm", p.height_mm},
          {"plate_mm", p.plate_mm},
          {"cells", p.cells},
          {"chamber_wall_mm", p.chamber_wall_mm},
          {"rib_depth_mm", p.rib_depth_mm},
          {"rib_thickness_mm", p.rib_thickness_mm},
          {"rib_spacing_mm", p.rib_spacing_mm},
          {"chamfer_mm", p.chamfer_mm},
          {"yaw_deg", p.yaw_deg},
          {"tilt_deg", p.tilt_deg},
          {"offset_mm", vec(p.offset_mm)},
          {"noise_mm", p.noise_mm},
          {"outlier_fraction", p.outlier_fraction},
          {"registration_mm", p.registration_mm},
          {"stations", p.stations},
          {"both_faces", p.both_faces},
          {"station_standoff_mm", p.station_standoff_mm},
          {"station_rise_mm", p.station_rise_mm},
          {"low_station_height_mm", p.low_station_height_mm},
          {"handheld_factor", p.handheld_factor},
          {"support_height_mm", p.support_height_mm},
          {"support_size_mm", p.support_size_mm},
          {"ground_margin_mm", p.ground_margin_mm},
          {"clutter_objects", p.clutter_objects},
          {"upper_deviation_mm", p.upper_deviation_mm},
          {"next_min_error_mm", p.next_min_error_mm},
          {"next_max_error_mm", p.next_max_error_mm},
          {"face_share", p.face_share},
          {"mixed_pixel_share", p.mixed_pixel_share},
          {"upper_frame", frameJson(p.upper_frame)},
          {"lower_frame", frameJson(p.lower_frame)},
          {"upper_lying", p.upper_lying},
          {"lower_lying", p.lower_lying},
          {"upper_face_tilt_mrad", p.upper_face_tilt_mrad},
          {"upper_face_tilt_azimuth_deg", p.upper_face_tilt_azimuth_deg},
          {"lower_face_tilt_mrad", p.lower_face_tilt_mrad},
          {"lower_face_tilt_azimuth_deg", p.lower_face_tilt_azimuth_deg},
          {"upper_face_warp_mm", p.upper_face_warp_mm},
          {"lower_face_warp_mm", p.lower_face_warp_mm},
          {"twist_deg", p.twist_deg},
          {"gap_cell_mm", p.gap_cell_mm},
          {"contact_gap_mm", p.contact_gap_mm}};
}

}  // namespace

json synthTruthJson(const engine::SynthPair& pair, const engine::SynthParams& params,
                    const SynthFiles& files) {
  json errors = json::array();
  for (const auto& e : pair.errors) {
    errors.push_back({{"corner", std::string(engine::cornerLabel(e.corner))},
                      {"error_mm", e.error_mm},
                      {"dx_mm", e.delta_mm.x()},
                      {"dy_mm", e.delta_mm.y()},
                      {"dz_mm", e.delta_mm.z()},
                      {"delta_plan_mm", vec(e.delta_plan_mm)}});
  }
  return {{"format", "towerscan-synth-truth"},
          {"version", 1},
          {"units", "mm"},
          {"coordinates", "scan frame"},
          {"upper", scanJson(pair.upper, "N", files.upper_ply, files.upper_ptx)},
          {"lower", scanJson(pair.lower, "N+1", files.lower_ply, files.lower_ptx)},
          {"corner_errors", errors},
          {"max_error_mm", pair.max_error_mm},
          {"min_error_mm", pair.min_error_mm},
          {"design_to_scan",
           {{"rotation", matrix(pair.design_to_scan.linear())},
            {"translation_mm", vec(Eigen::Vector3d(pair.design_to_scan.translation()))}}},
          {"separate_frames", pair.separate_frames},
          {"stack_twist_deg", pair.stack_twist_deg},
          {"seated", seatedJson(pair.seated)},
          {"parameters", paramsJson(params)},
          {"warnings", pair.warnings},
          {"elapsed_ms", pair.elapsed_ms}};
}

engine::FaceTruth faceTruthFromJson(const json& face) {
  engine::FaceTruth out;
  out.side = face.at("side").get<std::string>() == "upper" ? engine::FaceSide::Upper
                                                           : engine::FaceSide::Lower;
  out.plane.normal = vec3(face.at("plane").at("normal"));
  out.plane.point_mm = vec3(face.at("plane").at("point_mm"));
  const json& frame = face.at("frame");
  out.frame.origin_mm = vec3(frame.at("origin_mm"));
  out.frame.x_axis = vec3(frame.at("x_axis"));
  out.frame.y_axis = vec3(frame.at("y_axis"));
  out.frame.z_axis = vec3(frame.at("z_axis"));
  for (const engine::CornerName name : engine::kCornerNames) {
    const auto c = static_cast<std::size_t>(name);
    const std::string label(engine::cornerLabel(name));
    out.corners_mm[c] = vec3(face.at("corners").at(label));
    out.corners_plan_mm[c] = vec2(face.at("corners_plan_mm").at(label));
  }
  for (const auto& v : face.at("outline_mm")) out.outline_mm.push_back(vec3(v));
  for (const auto& v : face.at("outline_plan_mm")) out.outline_plan.vertices_mm.push_back(vec2(v));
  out.length_mm = face.at("length_mm").get<double>();
  out.width_mm = face.at("width_mm").get<double>();
  return out;
}

}  // namespace towerscan::api
