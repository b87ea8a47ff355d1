// Contour speed and accuracy on one end face: raster, conventional alpha and multiscale
// alpha, on a 62,668-point synthetic tower face (the gradient-contour paper's face size)
// and a compact 62,668-point face like the paper's chip, plus a 1M-point tower face; then
// the metrics of each method's outer outline on the upper end faces of 10M-point
// `towerscan synth` scans (sharp and 250 mm chamfers), against synth's exact outline.
// Prints the figures of docs/PERFORMANCE.md ("Contours"). Usage: contour_bench [repeats]

#include "engine/contours/AlphaShape.h"
#include "engine/contours/RasterContour.h"
#include "engine/core/Statistics.h"
#include "engine/metrics/ContourMetrics.h"
#include "engine/synth/SegmentSynth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace {

using towerscan::engine::ContourResult;
using towerscan::engine::median;
using towerscan::engine::Ring;

struct Rect {
  double x0, y0, x1, y1;
  [[nodiscard]] double area() const { return (x1 - x0) * (y1 - y0); }
};

Ring ringOf(const Rect& r, bool is_outer) {
  Ring ring;
  ring.vertices_mm = {{r.x0, r.y0}, {r.x1, r.y0}, {r.x1, r.y1}, {r.x0, r.y1}};
  if (!is_outer) std::reverse(ring.vertices_mm.begin(), ring.vertices_mm.end());
  ring.is_outer = is_outer;
  return ring;
}

struct Face {
  std::string name;
  std::vector<Eigen::Vector2d> points;
  std::vector<Ring> truth;
  /// The truth holds the outer outline only: compare the outer ring's points alone.
  bool outer_only = false;
};

/// Uniform points over disjoint rectangles, each moved by Gaussian noise.
std::vector<Eigen::Vector2d> sample(const std::vector<Rect>& parts, std::size_t n, double noise_mm,
                                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> areas;
  for (const Rect& r : parts) areas.push_back(r.area());
  std::discrete_distribution<std::size_t> pick(areas.begin(), areas.end());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> jitter(0.0, noise_mm);
  std::vector<Eigen::Vector2d> points(n);
  for (auto& p : points) {
    const Rect& r = parts[pick(rng)];
    p = {r.x0 + unit(rng) * (r.x1 - r.x0) + jitter(rng),
         r.y0 + unit(rng) * (r.y1 - r.y0) + jitter(rng)};
  }
  return points;
}

/// A 12.6 × 8.4 m end face: a 60 mm outer wall and two 60 mm chamber walls across it.
Face towerFace(std::size_t n) {
  const double w = 12600, h = 8400, t = 60;
  const std::vector<Rect> parts = {{0, 0, w, t},           {0, h - t, w, h},
                                   {0, t, t, h - t},       {w - t, t, w, h - t},
                                   {4170, t, 4230, h - t}, {8370, t, 8430, h - t}};
  Face face{"tower " + std::to_string(n), sample(parts, n, 1.0, 42), {ringOf({0, 0, w, h}, true)}};
  for (const Rect& chamber :
       {Rect{t, t, 4170, h - t}, Rect{4230, t, 8370, h - t}, Rect{8430, t, w - t, h - t}}) {
    face.truth.push_back(ringOf(chamber, false));
  }
  return face;
}

/// A compact 500 × 400 mm plate, the paper's chip-like case.
Face compactFace(std::size_t n) {
  const Rect plate{0, 0, 500, 400};
  return {"compact " + std::to_string(n), sample({plate}, n, 0.2, 7), {ringOf(plate, true)}};
}

double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

/// Wall time as the stage reports it (median and best) and this thread's CPU time
/// (median), which other processes on a shared machine do not inflate.
/// The end-face steel of segment N's upper face from a synth scan, in the truth's plan
/// frame. The face is a small share of a scan: about 45k points in a 10M-point scan.
Face synthFace(std::size_t points, double chamfer_mm) {
  towerscan::engine::SynthParams params;
  params.points = points;
  params.chamfer_mm = chamfer_mm;
  params.labels = true;
  params.seed = 3;
  const towerscan::engine::SynthScan scan = towerscan::engine::synthesizePair(params).upper;
  Face face{"synth " + std::to_string(points / 1'000'000) + "M, chamfer " +
                std::to_string(static_cast<int>(chamfer_mm)),
            {},
            {scan.face.outline_plan},
            true};
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Eigen::Vector3d p = scan.cloud.world(i);
    if (scan.labels[i] == towerscan::engine::SynthSurface::EndFace &&
        std::abs(scan.face.frame.height(p)) < 30.0) {
      face.points.push_back(scan.face.frame.toPlan(p));
    }
  }
  face.name += " (" + std::to_string(face.points.size()) + " pts)";
  return face;
}

struct Timing {
  double median_ms = 0;
  double min_ms = 0;
  double cpu_ms = 0;
};

Timing timeIt(int repeats, const std::function<ContourResult()>& run, ContourResult& last) {
  last = run();  // warm-up: first-touch allocation of the buffers
  std::vector<double> wall;
  std::vector<double> cpu;
  for (int i = 0; i < repeats; ++i) {
    const double start = threadCpuMs();
    last = run();
    cpu.push_back(threadCpuMs() - start);
    wall.push_back(last.elapsed_ms);
  }
  return {median(wall), *std::min_element(wall.begin(), wall.end()), median(cpu)};
}

void report(const Face& face, int repeats, const std::function<ContourResult()>& run) {
  ContourResult result;
  const Timing t = timeIt(repeats, run, result);
  ContourResult compared = result;
  if (face.outer_only) {
    compared.boundary_points_mm = towerscan::engine::outerBoundaryPoints(result);
    compared.rings.resize(1);
  }
  const auto m = towerscan::engine::compareContours(compared, face.truth, {.epsilon_mm = 1.0});
  const auto loose = towerscan::engine::compareContours(compared, face.truth, {.epsilon_mm = 5.0});
  std::printf(
      "| %-14s | %-48s | %8.2f | %8.2f | %8.2f | %6zu | %5zu | %6.1f | %6.1f | %6.2f | %6.2f | "
      "%5.3f | "
      "%8.1f |\n",
      face.name.c_str(), result.method.c_str(), t.median_ms, t.min_ms, t.cpu_ms,
      result.boundary_point_count, result.rings.size(), m.completeness_pct, loose.completeness_pct,
      m.hausdorff_mm, m.hausdorff_p95_mm, m.similarity, result.outer_length_mm);
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 21;
  std::printf(
      "| face | method | wall median ms | wall min ms | CPU median ms | boundary points | rings | "
      "C_comp %% (1 mm) | C_comp %% (5 mm) | D_H mm | D_H95 mm | C_SI | outer length mm |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Face& face : {towerFace(62'668), compactFace(62'668), towerFace(1'000'000),
                           synthFace(10'000'000, 0.0), synthFace(10'000'000, 250.0)}) {
    const bool big = face.points.size() > 100'000;
    report(face, repeats, [&] { return towerscan::engine::rasterContour(face.points, {}); });
    report(face, big ? 1 : std::max(1, repeats / 4),
           [&] { return towerscan::engine::alphaShapeContour(face.points, {.alpha_mm = 20.0}); });
    report(face, big ? 1 : std::max(1, repeats / 4),
           [&] { return towerscan::engine::multiscaleAlphaContour(face.points, {}); });
    report(face, big ? 1 : std::max(1, repeats / 4), [&] {
      return towerscan::engine::multiscaleAlphaContour(face.points, {.reference_spacing_mm = 2.0});
    });
  }
  return 0;
}
