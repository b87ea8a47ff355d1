// The whole analysis of one segment scan (issue 3): denoising on a voxel-downsampled
// copy, mapped back to the full cloud (the heavy neighbour searches stay small, the
// geometry keeps every point); end faces along the segment's own axis (EndFaces), each face's
// contour in its plan frame (alpha, multiscale alpha or raster), and its four outer corners (line
// fit by default, extremum optionally). A face whose contour or corners cannot be found is dropped
// with a warning when the other face survives; with neither, the stage's Error goes to the caller.
#include "engine/pipeline/Analyze.h"

#include "engine/contours/AlphaShape.h"
#include "engine/contours/ContourSample.h"
#include "engine/contours/RasterContour.h"
#include "engine/core/Error.h"
#include "engine/core/Format.h"
#include "engine/core/Statistics.h"
#include "engine/core/Stopwatch.h"
#include "engine/planes/EndFaces.h"
#include "engine/preprocess/Denoise.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/spatial/KdTree.h"

#include <sys/resource.h>

#include <ctime>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>

namespace towerscan::engine {
namespace {

double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double peakRssMib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
}

// Wall and process CPU time since construction.
struct StageClock {
  Stopwatch wall;
  double cpu_start_ms = processCpuMs();
};

class Stages {
 public:
  Stages(const ProgressFn& progress, ScanAnalysis& analysis)
      : progress_(progress), analysis_(analysis) {}

  /// Reports the start of `stage`; throws when the caller cancels.
  void begin(std::string_view stage, double fraction) const {
    if (progress_ && !progress_(stage, fraction)) {
      throw Error(std::string(stage), "cancelled", ErrorKind::Cancelled);
    }
  }
  void record(std::string stage, const StageClock& clock, std::size_t in, std::size_t out,
              std::size_t used = 0) {
    analysis_.timings.push_back({std::move(stage), clock.wall.elapsedMs(), in, out,
                                 processCpuMs() - clock.cpu_start_ms, peakRssMib(), used});
  }

 private:
  const ProgressFn& progress_;
  ScanAnalysis& analysis_;
};

ContourResult alphaContour(const std::vector<Eigen::Vector2d>& plan, const AnalysisParams& params,
                           double scale) {
  if (params.contour_method == ContourMethod::Alpha) {
    AlphaShapeParams alpha = params.alpha;
    alpha.alpha_mm *= scale;
    return alphaShapeContour(plan, alpha);
  }
  MultiscaleAlphaParams multiscale = params.multiscale;
  for (double& a : multiscale.alphas_mm) a *= scale;
  return multiscaleAlphaContour(plan, multiscale);
}

// Median distance from a face point to its nearest other one, on an even sample.
double faceSpacing(const std::vector<Eigen::Vector2d>& plan) {
  const KdTree2d tree(plan);
  const std::size_t stride = std::max<std::size_t>(1, plan.size() / 20000);
  std::vector<double> d;
  for (std::size_t i = 0; i < plan.size(); i += stride) {
    const Neighbours2d nb = tree.knn(plan[i], 2);
    if (nb.sq_distances_mm2.size() == 2) d.push_back(std::sqrt(nb.sq_distances_mm2[1]));
  }
  return median(std::move(d));
}

// The paper's radii suit a face scanned at 2–5 mm. A far sparser face falls apart into small
// pieces at them, and its largest outer ring is a fragment rather than the section (under
// half the perimeter of the outer walls): the contour is then redone with the radii scaled
// so that the largest is four times the face's point spacing, with a warning.
ContourResult contourOf(const std::vector<Eigen::Vector2d>& plan, const EndFacesResult& faces,
                        const AnalysisParams& params) {
  if (params.contour_method == ContourMethod::Raster) return rasterContour(plan, params.raster);
  ContourResult contour = alphaContour(plan, params, 1.0);
  const double perimeter = 2.0 * (faces.length_mm + faces.width_mm);
  if (!(faces.length_mm > 0.0 && faces.width_mm > 0.0) ||
      contour.outer_length_mm >= 0.5 * perimeter) {
    return contour;
  }
  const double largest = params.contour_method == ContourMethod::Alpha
                             ? params.alpha.alpha_mm
                             : *std::max_element(params.multiscale.alphas_mm.begin(),
                                                 params.multiscale.alphas_mm.end());
  const double spacing = faceSpacing(plan);
  const double scale = 4.0 * spacing / largest;
  if (!(scale > 1.0)) return contour;
  ContourResult wider = alphaContour(plan, params, scale);
  if (wider.outer_length_mm <= contour.outer_length_mm) return contour;
  // The wider radii's own warnings (points in no triangle, split rings) restate the
  // sparseness: the one warning says it, and what to do about it.
  wider.warnings = {"face points lie " + std::to_string(static_cast<int>(std::lround(spacing))) +
                    " mm apart, too sparse for the contour radii (made for 2-5 mm): its outer "
                    "ring was " +
                    std::to_string(static_cast<int>(std::lround(contour.outer_length_mm))) +
                    " mm long, so the contour was redone with radii " +
                    std::to_string(static_cast<int>(std::lround(scale))) +
                    "× as large; scan the end face denser for a sharper outline"};
  return wider;
}

FaceAnalysis analyzeFace(const Cloud& cloud, const EndFacesResult& faces, const EndFace& face,
                         const AnalysisParams& params, Stages& stages, double fraction) {
  const std::string side = face.side == FaceSide::Upper ? "upper" : "lower";
  FaceAnalysis out;
  out.side = face.side;
  out.plane = face.plane;
  out.frame = face.frame;
  out.face_points = face.indices.size();
  out.warnings = face.warnings;
  if (params.face_sample_points > 0) {
    const std::size_t n = face.plan_points_mm.size();
    const std::size_t stride = (n + params.face_sample_points - 1) / params.face_sample_points;
    for (std::size_t i = 0; i < n; i += std::max<std::size_t>(stride, 1))
      out.sample_mm.push_back(face.plan_points_mm[i].cast<float>());
  }
  std::vector<double> heights(face.indices.size());
  for (std::size_t i = 0; i < face.indices.size(); ++i)
    heights[i] = face.plane.signedDistance(cloud.world(face.indices[i]));
  out.height_grid = buildHeightGrid(face.plan_points_mm, heights, params.height_grid_cell_mm);

  stages.begin("contours", fraction);
  const StageClock contour_watch;
  // Every method gets the grid sample: the alpha shapes triangulate it, the raster draws
  // it at a pixel its spacing sets (a sub-millimetre face would need an oversized image).
  std::vector<Eigen::Vector2d> sampled;
  if (params.contour_sample.cell_mm > 0.0) {
    ContourSample sample = contourSample(face.plan_points_mm, params.contour_sample);
    if (!sample.all_points) sampled = std::move(sample.points_mm);
  }
  const auto& plan = sampled.empty() ? face.plan_points_mm : sampled;
  ContourResult contour = contourOf(plan, faces, params);
  stages.record("contours." + side, contour_watch, face.plan_points_mm.size(),
                contour.boundary_point_count, plan.size());
  out.contour_method = contour.method;
  out.rings = std::move(contour.rings);
  out.boundary_points = contour.boundary_point_count;
  out.outer_length_mm = contour.outer_length_mm;
  out.warnings.insert(out.warnings.end(), contour.warnings.begin(), contour.warnings.end());

  stages.begin("corners", fraction + 0.15);
  const StageClock corner_watch;
  CornerInput input;
  input.frame = face.frame;
  input.plane = face.plane;
  input.outer_boundary_mm = std::move(contour.boundary_points_mm);
  input.cloud = &cloud;
  // A lying segment's face is seen through its open end, its boundary filling the plate ring.
  if (faces.lying) input.face_points_mm = &face.plan_points_mm;
  const bool normal_up = face.plane.normal.dot(faces.axis) > 0.0;
  input.body_side = (face.side == FaceSide::Upper) == normal_up ? -1 : 1;
  // With fewer than four outer walls found, every point of the band near the face is a
  // candidate, so that the sides without a wall plane can still use their wall.
  if (faces.side_walls.size() >= 4) {
    for (const auto& wall : faces.side_walls) {
      input.wall_indices.insert(input.wall_indices.end(), wall.inliers.begin(), wall.inliers.end());
    }
  }
  const CornerResult corners = params.corner_method == CornerMethod::Extremum
                                   ? extremumCorners(input, params.extremum)
                                   : lineFitCorners(input, params.line_fit);
  stages.record("corners." + side, corner_watch, input.outer_boundary_mm.size(), 4,
                corners.points_used);
  out.corner_method = corners.method;
  out.corners = corners.corners;
  out.warnings.insert(out.warnings.end(), corners.warnings.begin(), corners.warnings.end());

  const auto at = [&](CornerName c) {
    return out.corners[static_cast<std::size_t>(c)].position_mm;
  };
  out.length_mm = 0.5 * ((at(CornerName::BottomRight) - at(CornerName::BottomLeft)).norm() +
                         (at(CornerName::TopRight) - at(CornerName::TopLeft)).norm());
  out.width_mm = 0.5 * ((at(CornerName::TopLeft) - at(CornerName::BottomLeft)).norm() +
                        (at(CornerName::TopRight) - at(CornerName::BottomRight)).norm());
  return out;
}

// A lying segment's face is trusted only with all four outer walls in view (the face's ring
// within each, LineFitCorners checks). From its plate ring alone the corners of synthetic lying
// scans came out 0.1-9 mm off (300k-1M points), the far side worst, beyond their stated
// uncertainty and the 0.5 mm a check needs (docs/METHODS.md).
void refuseUntrustedLying(const FaceAnalysis& face, const Eigen::Vector3d& axis) {
  if (face.corner_method == "linefit(walls+boundary)") return;
  double worst_mm = 0.0;
  for (const auto& c : face.corners) worst_mm = std::max(worst_mm, c.uncertainty_mm);
  const double from_vertical_deg =
      std::acos(std::min(1.0, std::abs(axis.z()))) * 180.0 / std::numbers::pi;
  throw Error("corners",
              "the segment lies on its side (axis " +
                  std::to_string(static_cast<int>(std::lround(from_vertical_deg))) +
                  "° from vertical) with outer walls out of view: its corners come from the "
                  "end face's plate ring alone (uncertain by up to " +
                  twoDecimals(worst_mm) +
                  " mm, and off by up to 9 mm on synthetic scans), so they are not trusted; "
                  "scan it standing or with its outer walls in view",
              ErrorKind::Unsupported);
}

// `owned` is the input itself when the caller gave it up: the denoised points are then kept
// in place rather than copied, which saves 12 bytes a point at the peak.
ScanAnalysis analyze(const Cloud& cloud, Cloud* owned, const AnalysisParams& params,
                     const Execution& execution, const ProgressFn& progress) {
  ScanAnalysis analysis;
  Stages stages(progress, analysis);
  analysis.input_points = cloud.size();

  stages.begin("preprocess", 0.0);
  if (cloud.empty()) throw Error("preprocess", "the scan is empty");
  if (cloud.size() < params.min_points) {
    throw Error("preprocess", "the scan is too small: " + std::to_string(cloud.size()) +
                                  " points, at least " + std::to_string(params.min_points) +
                                  " needed");
  }
  if (execution.threads < 1) throw Error("preprocess", "threads must be at least 1");
  Cloud kept_cloud;
  const Cloud* work = &cloud;
  if (params.denoise) {
    const StageClock watch;
    VoxelParams voxel_params{.leaf_mm = params.voxel.min_leaf_mm, .threads = execution.threads};
    if (params.voxel.max_voxels > 0) {
      const LeafChoice leaf = leafForVoxelBudget(cloud, params.voxel);
      if (leaf.leaf_mm > params.voxel.min_leaf_mm) {
        voxel_params.leaf_mm = leaf.leaf_mm;
        voxel_params.min_typical_share = params.voxel.min_typical_share;
      }
    }
    const std::size_t input_points = cloud.size();
    const VoxelResult voxels = voxelDownsample(cloud, voxel_params);
    analysis.denoise_leaf_mm = voxel_params.leaf_mm;
    stages.record("preprocess.voxel", watch, input_points, voxels.cloud.size());
    const StageClock denoise_watch;
    DenoiseParams denoise_params = params.denoising;
    denoise_params.seed = execution.seed;
    denoise_params.threads = execution.threads;
    const DenoiseResult denoised = denoise(voxels.cloud, denoise_params);
    stages.record("preprocess.denoise", denoise_watch, voxels.cloud.size(), denoised.kept.size());
    const StageClock map_watch;
    if (owned != nullptr) {
      keepInputPoints(voxels, denoised.kept, *owned);
      work = owned;
    } else {
      kept_cloud = selectPoints(cloud, expandToInput(voxels, denoised.kept, execution.threads));
      work = &kept_cloud;
    }
    stages.record("preprocess.map", map_watch, voxels.cloud.size(), work->size());
    analysis.warnings.insert(analysis.warnings.end(), voxels.warnings.begin(),
                             voxels.warnings.end());
    analysis.warnings.insert(analysis.warnings.end(), denoised.warnings.begin(),
                             denoised.warnings.end());
    stages.record("preprocess", watch, input_points, work->size());
  }
  analysis.kept_points = work->size();
  analysis.removed_fraction =
      1.0 - static_cast<double>(work->size()) / static_cast<double>(analysis.input_points);

  stages.begin("faces", 0.1);
  const StageClock faces_watch;
  EndFaceParams face_params = params.faces;
  face_params.seed = execution.seed;
  face_params.threads = execution.threads;
  const EndFacesResult faces = extractEndFaces(*work, face_params);
  std::size_t face_points = 0;
  for (const auto* f : {&faces.upper, &faces.lower})
    face_points += f->has_value() ? (*f)->indices.size() : 0;
  stages.record("faces", faces_watch, work->size(), face_points, faces.points_used);
  analysis.axis = faces.axis;
  analysis.warnings.insert(analysis.warnings.end(), faces.warnings.begin(), faces.warnings.end());
  std::optional<Error> first_error;
  double fraction = 0.5;
  for (const auto* face : {&faces.upper, &faces.lower}) {
    if (!face->has_value()) continue;
    const std::string side = (*face)->side == FaceSide::Upper ? "upper" : "lower";
    try {
      FaceAnalysis result = analyzeFace(*work, faces, **face, params, stages, fraction);
      if (faces.lying) refuseUntrustedLying(result, faces.axis);
      (result.side == FaceSide::Upper ? analysis.upper : analysis.lower) = std::move(result);
    } catch (const Error& e) {
      if (e.kind() == ErrorKind::Cancelled) throw;
      analysis.warnings.push_back(side + " face dropped: " + e.what());
      if (!first_error) first_error = e;
    }
    fraction += 0.25;
  }
  if (!analysis.upper && !analysis.lower) {
    if (first_error) throw *first_error;
    throw Error("faces", "no detectable end face", ErrorKind::NotFound);
  }
  stages.begin("done", 1.0);
  return analysis;
}

}  // namespace

ScanAnalysis analyzeScan(const Cloud& cloud, const AnalysisParams& params,
                         const Execution& execution, const ProgressFn& progress) {
  return analyze(cloud, nullptr, params, execution, progress);
}

ScanAnalysis analyzeScan(Cloud&& cloud, const AnalysisParams& params, const Execution& execution,
                         const ProgressFn& progress) {
  return analyze(cloud, &cloud, params, execution, progress);
}

}  // namespace towerscan::engine
