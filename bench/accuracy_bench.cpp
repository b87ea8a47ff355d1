// Accuracy figures for docs/ACCURACY.md: synthetic pairs (engine/synth) analysed by every
// contour × corner method, each corner against the truth and each corner error against
// the true error; and C_comp, D_H, C_SI of each contour method against the true outline.
// Each runs on sparse faces (the station model, ~0.5 % of a scan on the face) and on dense
// ones (--dense-faces: 30 % on the face, 2 % of those mixed pixels at the rim).
// Usage: accuracy_bench [POINTS=1000000] [SEED=1] [THREADS=2] [sparse|dense|both=both]
//                       [all|contours=all]
#include "engine/assembly/AssemblyCheck.h"
#include "engine/contours/AlphaShape.h"
#include "engine/contours/RasterContour.h"
#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/metrics/ContourMetrics.h"
#include "engine/pipeline/Analyze.h"
#include "engine/planes/EndFaces.h"
#include "engine/preprocess/Denoise.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/synth/SegmentSynth.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

using namespace towerscan::engine;

/// Synthetic pairs are generated stacked, in one frame: compared as they lie.
const AssemblyParams kSite = [] {
  AssemblyParams p;
  p.mode = PlacementMode::Site;
  return p;
}();

constexpr double kTargetMm = 1.0;

const char* contourName(ContourMethod m) {
  return m == ContourMethod::Raster ? "raster" : m == ContourMethod::Alpha ? "alpha" : "multiscale";
}

/// The face the pipeline would find (same preprocessing and end-face parameters).
std::optional<EndFace> pipelineFace(const SynthScan& scan, const AnalysisParams& params,
                                    const Execution& run) {
  const VoxelResult voxels = voxelDownsample(
      scan.cloud,
      {.leaf_mm = params.voxel.min_leaf_mm, .record_point_voxel = true, .threads = run.threads});
  DenoiseParams denoise_params = params.denoising;
  denoise_params.seed = run.seed;
  denoise_params.threads = run.threads;
  const DenoiseResult denoised = denoise(voxels.cloud, denoise_params);
  const Cloud kept = selectPoints(scan.cloud, expandToInput(voxels, denoised.kept, run.threads));
  EndFaceParams face_params = params.faces;
  face_params.seed = run.seed;
  face_params.threads = run.threads;
  const EndFacesResult faces = extractEndFaces(kept, face_params);
  return scan.face.side == FaceSide::Upper ? faces.upper : faces.lower;
}

void contourMetrics(const char* scenario, const SynthScan& scan, const AnalysisParams& params,
                    const Execution& run) {
  const char* side = scan.face.side == FaceSide::Upper ? "upper" : "lower";
  const std::optional<EndFace> face = pipelineFace(scan, params, run);
  if (!face) {
    std::printf("%-14s %-5s face not found\n", scenario, side);
    return;
  }
  // The truth is the outer outline: compare the boundary points near it (the inner
  // boundaries of the 60 mm plates and chamber walls have no truth outline).
  Ring truth;
  for (const auto& p : scan.face.outline_mm) truth.vertices_mm.push_back(face->frame.toPlan(p));
  const std::vector<Eigen::Vector2d> samples = sampleRings({truth}, 5.0);
  for (const ContourMethod method :
       {ContourMethod::MultiscaleAlpha, ContourMethod::Alpha, ContourMethod::Raster}) {
    try {
      const Stopwatch watch;
      ContourResult contour = method == ContourMethod::Raster
                                  ? rasterContour(face->plan_points_mm, {})
                              : method == ContourMethod::Alpha
                                  ? alphaShapeContour(face->plan_points_mm, params.alpha)
                                  : multiscaleAlphaContour(face->plan_points_mm, params.multiscale);
      const double ms = watch.elapsedMs();
      std::vector<Eigen::Vector2d> outer;
      for (const auto& p : contour.boundary_points_mm) {
        double best = 1e300;
        for (const auto& q : samples) best = std::min(best, (p - q).squaredNorm());
        if (best < 30.0 * 30.0) outer.push_back(p);
      }
      contour.boundary_points_mm = outer;
      const ContourMetrics m = compareContours(contour, {truth}, {.epsilon_mm = 1.0});
      const ContourMetrics m2 = compareContours(contour, {truth}, {.epsilon_mm = 2.0});
      std::printf(
          "%-14s %-5s %-10s %8zu face pts %6zu outer bnd  C_comp(1) %5.1f %%  C_comp(2) %5.1f %%  "
          "D_H %7.2f mm  D_H95 %6.2f mm (out %5.2f, cover %6.2f)  C_SI %.3f  %7.1f ms\n",
          scenario, side, contourName(method), face->plan_points_mm.size(), outer.size(),
          m.completeness_pct, m2.completeness_pct, m.hausdorff_mm, m.hausdorff_p95_mm,
          m.p95_extracted_to_reference_mm, m.p95_reference_to_extracted_mm, m.similarity, ms);
    } catch (const Error& e) {
      std::printf("%-14s %-5s %-10s ERROR %s\n", scenario, side, contourName(method), e.what());
    }
  }
}

void cornerAccuracy(const char* scenario, const SynthPair& pair, AnalysisParams params,
                    const Execution& run, bool& all_pass) {
  for (const ContourMethod contour :
       {ContourMethod::MultiscaleAlpha, ContourMethod::Alpha, ContourMethod::Raster}) {
    for (const CornerMethod corners : {CornerMethod::LineFit, CornerMethod::Extremum}) {
      params.contour_method = contour;
      params.corner_method = corners;
      const char* cname = corners == CornerMethod::LineFit ? "linefit" : "extremum";
      std::printf("%-14s %-10s %-8s ", scenario, contourName(contour), cname);
      try {
        const Stopwatch watch;
        const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
        const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
        const double ms = watch.elapsedMs() / 2.0;
        if (!upper.upper || !lower.lower) {
          std::printf("face missing\n");
          if (corners == CornerMethod::LineFit) all_pass = false;
          continue;
        }
        const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, kSite);
        double worst_corner = 0.0;
        double worst_error = 0.0;
        std::string line;
        char buf[64];
        for (std::size_t c = 0; c < 4; ++c) {
          const double du =
              (upper.upper->corners[c].position_mm - pair.upper.face.corners_mm[c]).norm();
          const double dl =
              (lower.lower->corners[c].position_mm - pair.lower.face.corners_mm[c]).norm();
          const double de = std::abs(report.pairs[c].error_mm - pair.errors[c].error_mm);
          worst_corner = std::max({worst_corner, du, dl});
          worst_error = std::max(worst_error, de);
          std::snprintf(buf, sizeof buf, " %s %.3f/%.3f/%.3f",
                        std::string(cornerLabel(kCornerNames[c])).c_str(), du, dl, de);
          line += buf;
        }
        const bool pass = worst_corner <= kTargetMm && worst_error <= kTargetMm;
        if (corners == CornerMethod::LineFit && contour == ContourMethod::MultiscaleAlpha)
          all_pass = all_pass && pass;
        std::printf("max corner %8.3f mm  max error dev %8.3f mm  %s  %6.0f ms/scan |%s\n",
                    worst_corner, worst_error, pass ? "PASS" : "fail", ms, line.c_str());
      } catch (const Error& e) {
        std::printf("ERROR %s\n", e.what());
        if (corners == CornerMethod::LineFit && contour == ContourMethod::MultiscaleAlpha)
          all_pass = false;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t points = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1'000'000;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const std::string faces = argc > 4 ? argv[4] : "both";
  const bool corners = argc > 5 ? std::string(argv[5]) != "contours" : true;
  if (faces != "sparse" && faces != "dense" && faces != "both") {
    std::fprintf(stderr, "accuracy_bench: faces must be sparse, dense or both\n");
    return 2;
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::printf(
      "accuracy_bench: %zu points per scan, seed %llu, %d threads, 1 mm noise, 6 %% outliers\n",
      points, static_cast<unsigned long long>(seed), threads);
  std::printf(
      "per corner: upper-corner deviation / lower-corner deviation / corner-error deviation, mm\n");
  const AnalysisParams params;
  const Execution run{.threads = threads};
  bool all_pass = true;
  for (const bool dense : {false, true}) {
    if ((dense && faces == "sparse") || (!dense && faces == "dense")) continue;
    for (const bool hard : {false, true}) {
      SynthParams synth;
      synth.points = points;
      synth.seed = seed;
      synth.threads = threads;
      if (hard) synth = chamferedTurnedTiltedOffset(synth);
      if (dense) synth = denseFaces(synth);
      const std::string scenario =
          std::string(hard ? "chamfer" : "sharp") + (dense ? " dense" : " sparse");
      const SynthPair pair = synthesizePair(synth);
      std::printf("\n%s: true errors", scenario.c_str());
      for (const auto& e : pair.errors)
        std::printf(" %s %.2f", std::string(cornerLabel(e.corner)).c_str(), e.error_mm);
      std::printf(
          " mm; end face %.1f %% / %.1f %% of the scans\n",
          100.0 *
              static_cast<double>(
                  pair.upper.points_by_surface[static_cast<std::size_t>(SynthSurface::EndFace)]) /
              static_cast<double>(pair.upper.cloud.size()),
          100.0 *
              static_cast<double>(
                  pair.lower.points_by_surface[static_cast<std::size_t>(SynthSurface::EndFace)]) /
              static_cast<double>(pair.lower.cloud.size()));
      if (corners) cornerAccuracy(scenario.c_str(), pair, params, run, all_pass);
      contourMetrics(scenario.c_str(), pair.upper, params, run);
      contourMetrics(scenario.c_str(), pair.lower, params, run);
    }
  }
  std::printf("\ndefault pipeline (multiscale + linefit) within %.1f mm everywhere: %s\n",
              kTargetMm, all_pass ? "yes" : "NO");
  return all_pass ? 0 : 1;
}
