#include "api/ErectionJson.h"

#include "service/JsonVectors.h"
#include "engine/core/Geometry.h"

#include <array>
#include <optional>
#include <string>

namespace towerscan::api {
namespace {

using nlohmann::json;
using service::vec;

template <typename T>
json orNull(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

json byCorner(const std::array<double, 4>& v) {
  json out = json::object();
  for (const engine::CornerName c : engine::kCornerNames)
    out[std::string(engine::cornerLabel(c))] = v[static_cast<std::size_t>(c)];
  return out;
}

json pointJson(const engine::TowerPoint& p) {
  return {{"height_mm", p.height_mm},
          {"axis_offset_mm", vec(p.axis_offset_mm)},
          {"offset_mm", p.axis_offset_mm.norm()},
          {"lean_mrad", p.lean_mrad},
          {"lean_xy_mrad", vec(p.lean_xy_mrad)},
          {"verticality_limit_mm", p.limit_mm},
          {"vertical_pass", p.vertical_pass}};
}

/// The tower-frame part of a joint (null figures above a break).
void towerFigures(json& j, const engine::ErectionJoint& joint) {
  j["height_mm"] = joint.at ? json(joint.at->height_mm) : json(nullptr);
  j["axis_offset_mm"] = joint.at ? vec(joint.at->axis_offset_mm) : json(nullptr);
  j["lean_mrad"] = joint.at ? json(joint.at->lean_mrad) : json(nullptr);
  j["lean_xy_mrad"] = joint.at ? vec(joint.at->lean_xy_mrad) : json(nullptr);
  j["verticality_limit_mm"] = joint.at ? json(joint.at->limit_mm) : json(nullptr);
  j["vertical_pass"] = joint.at ? json(joint.at->vertical_pass) : json(nullptr);
  j["pass"] = orNull(joint.pass);
}

json topJson(const std::optional<engine::ErectionTop>& top) {
  return top ? pointJson(top->point) : json(nullptr);
}

}  // namespace

json erectionJson(const std::string& tower, const std::vector<engine::ErectionSegment>& segments,
                  const engine::ErectionResult& erection,
                  const engine::CorrectionResult& corrections,
                  const engine::CorrectionParams& correction_params) {
  json doc;
  doc["tower"] = tower;
  json segs = json::array();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const auto& s = segments[i];
    segs.push_back({{"name", s.name},
                    {"order", s.order},
                    {"analysed", s.analysis != nullptr},
                    {"problem", s.problem.empty() ? json(nullptr) : json(s.problem)},
                    {"placed", erection.poses[i].has_value()}});
  }
  doc["segments"] = segs;
  json joints = json::array();
  for (const auto& jt : erection.joints) {
    const bool seated = jt.broken.empty();
    json j = {{"lower_segment", segments[jt.lower].name},
              {"upper_segment", segments[jt.upper].name},
              {"seated", seated},
              {"broken", seated ? json(nullptr) : json(jt.broken)}};
    towerFigures(j, jt);
    j["joint_lean_mrad"] = seated ? json(jt.joint_lean_mrad) : json(nullptr);
    j["twist_deg"] = seated ? json(jt.twist_deg) : json(nullptr);
    j["corner_steps_mm"] = seated ? byCorner(jt.corner_steps_mm) : json(nullptr);
    j["max_corner_step_mm"] = seated ? json(jt.max_corner_step_mm) : json(nullptr);
    j["step_pass"] = orNull(jt.step_pass);
    j["contact_ratio"] = orNull(jt.contact_ratio);
    j["contact_pass"] = orNull(jt.contact_pass);
    j["warnings"] = jt.warnings;
    joints.push_back(j);
  }
  doc["joints"] = joints;
  doc["top"] = topJson(erection.top);
  const auto& t = erection.tolerances;
  doc["tolerances"] = {
      {"verticality", t.verticality_mm
                          ? std::to_string(*t.verticality_mm) + " mm"
                          : "H/" + std::to_string(static_cast<long>(t.verticality_ratio))},
      {"verticality_ratio", t.verticality_ratio},
      {"verticality_mm", orNull(t.verticality_mm)},
      {"corner_step_mm", t.corner_step_mm},
      {"min_contact_ratio", t.min_contact_ratio}};
  doc["pass"] = erection.pass;
  json fixes = json::array();
  for (const auto& c : corrections.corrections) {
    const auto& jt = erection.joints[c.joint];
    fixes.push_back({{"joint", c.joint},
                     {"lower_segment", segments[jt.lower].name},
                     {"upper_segment", segments[jt.upper].name},
                     {"reason", c.reason},
                     {"method", c.method},
                     {"shims_mm", byCorner(c.shims_mm)},
                     {"shims_within_max", c.shims_within_max},
                     {"max_shim_mm", correction_params.max_shim_mm},
                     {"shim_resolution_mm", correction_params.shim_resolution_mm},
                     {"machining_mm", byCorner(c.machining_mm)},
                     {"tilt_mrad", vec(c.tilt_mrad)},
                     {"lean_after_mrad", c.lean_after_mrad},
                     {"top_offset_after_mm",
                      c.top_offset_after_mm ? vec(*c.top_offset_after_mm) : json(nullptr)}});
  }
  doc["corrections"] = fixes;
  json after = json::array();
  for (const auto& jt : corrections.joints) {
    json j = {{"lower_segment", segments[jt.lower].name},
              {"upper_segment", segments[jt.upper].name}};
    towerFigures(j, jt);
    after.push_back(j);
  }
  doc["after_corrections"] = {{"joints", after},
                              {"top", topJson(corrections.top)},
                              {"pass", corrections.pass},
                              {"warnings", corrections.warnings}};
  doc["warnings"] = erection.warnings;
  return doc;
}

json towerTruthJson(const engine::TowerSynthTruth& truth, const engine::TowerSynthParams& params,
                    const std::vector<std::string>& files) {
  json doc;
  doc["segments"] = files;
  doc["top_axis_offset_mm"] = vec(truth.top.axis_offset_mm);
  doc["top_height_mm"] = truth.top.height_mm;
  doc["top_lean_mrad"] = truth.top.lean_mrad;
  doc["top_lean_xy_mrad"] = vec(truth.top.lean_xy_mrad);
  json joints = json::array();
  for (std::size_t i = 0; i < truth.joints.size(); ++i) {
    const auto& j = truth.joints[i];
    joints.push_back({{"lower_segment", files[i]},
                      {"upper_segment", files[i + 1]},
                      {"height_mm", j.height_mm},
                      {"axis_offset_mm", vec(j.axis_offset_mm)},
                      {"lean_mrad", j.lean_mrad},
                      {"lean_xy_mrad", vec(j.lean_xy_mrad)},
                      {"joint_lean_mrad", j.joint_lean_mrad}});
  }
  doc["joints"] = joints;
  json design_x = json::array();
  for (const auto& x : truth.design_x) design_x.push_back(vec(x));
  doc["design_x"] = design_x;
  json faces = json::array();
  for (std::size_t i = 0; i < truth.lower_faces.size(); ++i) {
    const auto face = [](const engine::TowerFaceTruth& f) {
      return json{{"tilt_mrad", f.tilt_mrad},
                  {"tilt_azimuth_deg", f.tilt_azimuth_deg},
                  {"warp_mm", f.warp_mm}};
    };
    faces.push_back({{"lower", face(truth.lower_faces[i])}, {"upper", face(truth.upper_faces[i])}});
  }
  doc["faces"] = faces;
  const auto& p = params.scan;
  doc["parameters"] = {{"segments", params.segments},
                       {"points", p.points},
                       {"seed", p.seed},
                       {"noise_mm", p.noise_mm},
                       {"length_mm", p.length_mm},
                       {"width_mm", p.width_mm},
                       {"height_mm", p.height_mm},
                       {"max_face_tilt_mrad", params.max_face_tilt_mrad},
                       {"max_face_warp_mm", params.max_face_warp_mm},
                       {"warp_mismatch_mm", params.warp_mismatch_mm},
                       {"corner_deviation_mm", params.corner_deviation_mm},
                       {"own_frames", params.own_frames}};
  doc["frame"] =
      "tower frame: the bottom segment's lower face standing level; origin its corner centroid, z "
      "its normal (the design vertical), x its plan x";
  doc["warnings"] = truth.warnings;
  return doc;
}

}  // namespace towerscan::api
