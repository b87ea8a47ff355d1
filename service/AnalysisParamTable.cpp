#include "service/AnalysisParamTable.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <system_error>

namespace towerscan::service {
namespace {

using engine::AnalysisParams;
using nlohmann::json;

// One row: the echoed name and the member it names.
#define TOWERSCAN_PARAM(name, member)                               \
  AnalysisParam {                                                   \
    name, [](AnalysisParams& p) -> ParamField { return &p.member; } \
  }

const std::vector<AnalysisParam> kTable = {
    TOWERSCAN_PARAM("min_points", min_points),
    TOWERSCAN_PARAM("denoise", denoise),
    TOWERSCAN_PARAM("denoise_leaf_mm", voxel.min_leaf_mm),
    TOWERSCAN_PARAM("denoise_max_voxels", voxel.max_voxels),
    TOWERSCAN_PARAM("denoise_min_typical_share", voxel.min_typical_share),
    TOWERSCAN_PARAM("denoise_sample_points", voxel.sample_points),
    TOWERSCAN_PARAM("denoising.k_neighbours", denoising.k_neighbours),
    TOWERSCAN_PARAM("denoising.min_body_spread_mm", denoising.min_body_spread_mm),
    TOWERSCAN_PARAM("denoising.radius_factor", denoising.radius_factor),
    TOWERSCAN_PARAM("denoising.min_cluster_fraction", denoising.min_cluster_fraction),
    TOWERSCAN_PARAM("denoising.attach_gap_mm", denoising.attach_gap_mm),
    TOWERSCAN_PARAM("denoising.link_gap_factor", denoising.link_gap_factor),
    TOWERSCAN_PARAM("denoising.ground.enabled", denoising.ground.enabled),
    TOWERSCAN_PARAM("denoising.ground.band_mm", denoising.ground.band_mm),
    TOWERSCAN_PARAM("denoising.ground.search_height_mm", denoising.ground.search_height_mm),
    TOWERSCAN_PARAM("denoising.ground.max_tilt_deg", denoising.ground.max_tilt_deg),
    TOWERSCAN_PARAM("denoising.ground.iterations", denoising.ground.iterations),
    TOWERSCAN_PARAM("denoising.ground.min_inlier_fraction", denoising.ground.min_inlier_fraction),
    TOWERSCAN_PARAM("denoising.ground.min_coverage", denoising.ground.min_coverage),
    TOWERSCAN_PARAM("denoising.ground.coverage_cell_mm", denoising.ground.coverage_cell_mm),
    TOWERSCAN_PARAM("denoising.supports.enabled", denoising.supports.enabled),
    TOWERSCAN_PARAM("denoising.supports.slice_mm", denoising.supports.slice_mm),
    TOWERSCAN_PARAM("denoising.supports.cell_mm", denoising.supports.cell_mm),
    TOWERSCAN_PARAM("denoising.supports.jump_ratio", denoising.supports.jump_ratio),
    TOWERSCAN_PARAM("denoising.supports.min_cell_points", denoising.supports.min_cell_points),
    TOWERSCAN_PARAM("denoising.supports.face_slab_mm", denoising.supports.face_slab_mm),
    TOWERSCAN_PARAM("faces.plane_sample_points", faces.plane_sample_points),
    TOWERSCAN_PARAM("faces.planes.distance_threshold_mm", faces.planes.distance_threshold_mm),
    TOWERSCAN_PARAM("faces.planes.confidence", faces.planes.confidence),
    TOWERSCAN_PARAM("faces.planes.min_points", faces.planes.min_points),
    TOWERSCAN_PARAM("faces.planes.min_candidate_points", faces.planes.min_candidate_points),
    TOWERSCAN_PARAM("faces.planes.max_planes", faces.planes.max_planes),
    TOWERSCAN_PARAM("faces.planes.merge_angle_deg", faces.planes.merge_angle_deg),
    TOWERSCAN_PARAM("faces.planes.merge_fraction", faces.planes.merge_fraction),
    TOWERSCAN_PARAM("faces.planes.score_sample_points", faces.planes.score_sample_points),
    TOWERSCAN_PARAM("faces.planes.max_iterations", faces.planes.max_iterations),
    TOWERSCAN_PARAM("faces.planes.min_inlier_ratio", faces.planes.min_inlier_ratio),
    TOWERSCAN_PARAM("faces.wall_min_share", faces.wall_min_share),
    TOWERSCAN_PARAM("faces.axis.wall_tilt_deg", faces.axis.wall_tilt_deg),
    TOWERSCAN_PARAM("faces.axis.max_axis_tilt_deg", faces.axis.max_axis_tilt_deg),
    TOWERSCAN_PARAM("faces.axis.min_fill", faces.axis.min_fill),
    TOWERSCAN_PARAM("faces.axis.up_hint", faces.axis.up_hint),
    TOWERSCAN_PARAM("faces.band_mm", faces.band_mm),
    TOWERSCAN_PARAM("faces.max_fit_points", faces.max_fit_points),
    TOWERSCAN_PARAM("faces.radius_mm", faces.radius_mm),
    TOWERSCAN_PARAM("faces.min_neighbours", faces.min_neighbours),
    TOWERSCAN_PARAM("faces.fit_threshold_mm", faces.fit_threshold_mm),
    TOWERSCAN_PARAM("faces.reject_k", faces.reject_k),
    TOWERSCAN_PARAM("faces.face_tolerance_mm", faces.face_tolerance_mm),
    TOWERSCAN_PARAM("faces.max_face_tilt_deg", faces.max_face_tilt_deg),
    TOWERSCAN_PARAM("faces.min_face_contrast", faces.min_face_contrast),
    TOWERSCAN_PARAM("faces.face_probe_mm", faces.face_probe_mm),
    TOWERSCAN_PARAM("faces.min_face_points", faces.min_face_points),
    TOWERSCAN_PARAM("faces.footprint_margin_mm", faces.footprint_margin_mm),
    TOWERSCAN_PARAM("contour_sample.cell_mm", contour_sample.cell_mm),
    TOWERSCAN_PARAM("contour_sample.max_cells", contour_sample.max_cells),
    TOWERSCAN_PARAM("contour_sample.keep_all_share", contour_sample.keep_all_share),
    TOWERSCAN_PARAM("alphas_mm", multiscale.alphas_mm),
    TOWERSCAN_PARAM("multiscale.delta_mm", multiscale.delta_mm),
    TOWERSCAN_PARAM("multiscale.reference_spacing_mm", multiscale.reference_spacing_mm),
    TOWERSCAN_PARAM("alpha_mm", alpha.alpha_mm),
    TOWERSCAN_PARAM("raster.pixel_mm", raster.pixel_mm),
    TOWERSCAN_PARAM("raster.pixel_per_spacing", raster.pixel_per_spacing),
    TOWERSCAN_PARAM("raster.close_px", raster.close_px),
    TOWERSCAN_PARAM("raster.sigma_px", raster.sigma_px),
    TOWERSCAN_PARAM("raster.min_gradient_ratio", raster.min_gradient_ratio),
    TOWERSCAN_PARAM("raster.ring_tolerance_px", raster.ring_tolerance_px),
    TOWERSCAN_PARAM("raster.min_ring_area_px", raster.min_ring_area_px),
    TOWERSCAN_PARAM("raster.max_image_px", raster.max_image_px),
    TOWERSCAN_PARAM("line_fit.band_near_mm", line_fit.band_near_mm),
    TOWERSCAN_PARAM("line_fit.band_far_mm", line_fit.band_far_mm),
    TOWERSCAN_PARAM("line_fit.side_tolerance_mm", line_fit.side_tolerance_mm),
    TOWERSCAN_PARAM("line_fit.outward_search_mm", line_fit.outward_search_mm),
    TOWERSCAN_PARAM("line_fit.corner_margin_mm", line_fit.corner_margin_mm),
    TOWERSCAN_PARAM("line_fit.min_coverage", line_fit.min_coverage),
    TOWERSCAN_PARAM("line_fit.min_wall_points", line_fit.min_wall_points),
    TOWERSCAN_PARAM("line_fit.boundary_floor_mm", line_fit.boundary_floor_mm),
    TOWERSCAN_PARAM("line_fit.max_boundary_gap_mm", line_fit.max_boundary_gap_mm),
    TOWERSCAN_PARAM("line_fit.fallback_band_far_mm", line_fit.fallback_band_far_mm),
    TOWERSCAN_PARAM("line_fit.fallback_search_mm", line_fit.fallback_search_mm),
    TOWERSCAN_PARAM("line_fit.fallback_sigma_mm", line_fit.fallback_sigma_mm),
    TOWERSCAN_PARAM("line_fit.max_wall_points", line_fit.max_wall_points),
    TOWERSCAN_PARAM("line_fit.irls_iterations", line_fit.irls_iterations),
    TOWERSCAN_PARAM("extremum_gamma", extremum.gamma),
    TOWERSCAN_PARAM("extremum_score_window_mm", extremum.score_window_mm),
    TOWERSCAN_PARAM("face_sample_points", face_sample_points),
    TOWERSCAN_PARAM("height_grid_cell_mm", height_grid_cell_mm),
};

#undef TOWERSCAN_PARAM

// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a chain of string +.
std::string joined(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (const std::string_view part : parts) out.append(part);
  return out;
}

[[noreturn]] void badValue(std::string_view name, std::string_view value, std::string_view what) {
  throw engine::Error("params", joined({name, ": \"", value, "\" is not ", what}));
}

template <typename T>
T parseNumber(std::string_view name, std::string_view text, std::string_view what) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) badValue(name, text, what);
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) badValue(name, text, what);
  }
  return value;
}

std::vector<double> parseList(std::string_view name, std::string_view text) {
  std::vector<double> out;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    out.push_back(parseNumber<double>(name, text.substr(start, comma - start),
                                      "a list of numbers separated by commas"));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

}  // namespace

const std::vector<AnalysisParam>& analysisParamTable() {
  return kTable;
}

void setAnalysisParam(AnalysisParams& params, std::string_view name, std::string_view value) {
  for (const AnalysisParam& row : kTable) {
    if (row.name != name) continue;
    std::visit(
        [&](auto* field) {
          using T = std::remove_pointer_t<decltype(field)>;
          if constexpr (std::is_same_v<T, bool>) {
            if (value != "true" && value != "false") badValue(name, value, "true or false");
            *field = value == "true";
          } else if constexpr (std::is_same_v<T, std::vector<double>>) {
            *field = parseList(name, value);
          } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
            const std::vector<double> xyz = parseList(name, value);
            if (xyz.size() != 3) badValue(name, value, "three numbers x,y,z");
            *field = {xyz[0], xyz[1], xyz[2]};
          } else if constexpr (std::is_same_v<T, double>) {
            *field = parseNumber<double>(name, value, "a number");
          } else {
            *field = parseNumber<T>(name, value, "a whole number of its range");
          }
        },
        row.field(params));
    return;
  }
  throw engine::Error("params", joined({"no analysis parameter \"", name,
                                        "\" (the names are those of the report's method, e.g. "
                                        "faces.band_mm; docs/REPORT.md lists them)"}));
}

void setAnalysisParam(AnalysisParams& params, std::string_view assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    throw engine::Error("params", joined({"\"", assignment, "\" is not NAME=VALUE"}));
  }
  setAnalysisParam(params, assignment.substr(0, eq), assignment.substr(eq + 1));
}

json analysisParamValues(const AnalysisParams& params) {
  AnalysisParams copy = params;  // the table's fields are writable
  json out = json::object();
  for (const AnalysisParam& row : kTable) {
    json value = std::visit(
        [](auto* field) -> json {
          using T = std::remove_pointer_t<decltype(field)>;
          if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
            return json::array({field->x(), field->y(), field->z()});
          } else {
            return *field;
          }
        },
        row.field(copy));
    std::string pointer = joined({"/", row.name});
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    out[json::json_pointer(pointer)] = std::move(value);
  }
  return out;
}

}  // namespace towerscan::service
