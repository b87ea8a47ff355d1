// Plane segmentation and end-face extraction on synthetic segment scans: time per stage
// and the face planes against the synth truth. Figures for docs/PERFORMANCE.md and
// docs/ACCURACY.md.
//
//   planes_bench [points_per_scan=1000000] [threads=2] [seed=1]
//
// Runs both scans of a `synthesizePair` pair as generated (ground, supports, hall wall,
// clutter and outliers included, no preprocessing), then the chamfered, turned, tilted and
// offset variant. CPU times (all threads) are printed beside wall times, since the wall
// time on a shared machine says little. "axis" is the angle between the wall axis and
// the truth face normal (N+1 leans by design, so it is not zero there).

#include "engine/planes/EndFaces.h"
#include "engine/planes/PlaneSegmentation.h"
#include "engine/synth/SegmentSynth.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <string>

namespace {

using namespace towerscan::engine;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 /
         std::numbers::pi;
}

void runScan(const char* name, const SynthScan& scan, int threads, std::uint64_t seed) {
  EndFaceParams params;
  params.threads = threads;
  params.seed = seed;
  const std::clock_t c0 = std::clock();
  const auto faces = extractEndFaces(scan.cloud, params);
  const double faces_cpu_ms = 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const FaceTruth& truth = scan.face;
  const auto& found = truth.side == FaceSide::Upper ? faces.upper : faces.lower;
  std::printf("%-6s %9zu pts  end faces %7.1f ms (CPU %7.1f ms)  walls %zu  axis %.4f deg", name,
              scan.cloud.size(), faces.elapsed_ms, faces_cpu_ms, faces.side_walls.size(),
              angleDeg(faces.axis, truth.frame.z_axis));
  if (!found) {
    std::printf("  FACE NOT FOUND\n");
  } else {
    double worst = 0.0;
    for (const auto& c : truth.corners_mm)
      worst = std::max(worst, std::abs(found->plane.signedDistance(c)));
    std::size_t on_truth = 0;
    if (!scan.labels.empty())
      for (const auto i : found->indices) on_truth += scan.labels[i] == SynthSurface::EndFace;
    const double truth_points = static_cast<double>(
        scan.points_by_surface[static_cast<std::size_t>(SynthSurface::EndFace)]);
    std::printf(
        "  plane %.4f deg, corners off plane <= %.3f mm, rms %.2f mm, contrast %.1f, %zu face pts "
        "(%.1f %% "
        "labelled face, %.1f %% of face labels), x %.4f deg\n",
        angleDeg(found->plane.normal, truth.plane.normal), worst, found->rms_mm, found->contrast,
        found->indices.size(),
        100.0 * static_cast<double>(on_truth) / static_cast<double>(found->indices.size()),
        100.0 * static_cast<double>(on_truth) / truth_points,
        angleDeg(found->frame.x_axis, truth.frame.x_axis));
  }
  for (const auto& w : faces.warnings) std::printf("         warning: %s\n", w.c_str());

  PlaneSegmentationParams pp;
  pp.threads = threads;
  pp.seed = seed;
  pp.distance_threshold_mm = 10.0;
  pp.min_points = scan.cloud.size() / 100;
  const std::clock_t c1 = std::clock();
  const auto planes = segmentPlanes(scan.cloud, pp);
  const double planes_cpu_ms = 1000.0 * static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
  std::printf(
      "         segmentPlanes on all points: %zu planes, %zu unassigned, %zu hypotheses, "
      "%.1f ms (CPU %.1f ms)\n",
      planes.planes.size(), planes.unassigned, planes.iterations, planes.elapsed_ms, planes_cpu_ms);
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t points = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1'000'000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
  for (const bool turned : {false, true}) {
    SynthParams sp;
    sp.points = points;
    sp.seed = seed;
    sp.labels = true;
    sp.threads = threads;
    if (turned) sp = chamferedTurnedTiltedOffset(sp);
    const SynthPair pair = synthesizePair(sp);
    std::printf("%s pair, %zu points per scan, %d threads\n",
                turned ? "chamfered 250 mm, turned 12 deg, tilted 0.4 deg, offset" : "sharp",
                points, threads);
    runScan("upper", pair.upper, threads, seed);
    runScan("lower", pair.lower, threads, seed);
  }
  return 0;
}
