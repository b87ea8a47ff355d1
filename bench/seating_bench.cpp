// Seating figures for docs/ACCURACY.md ("Seating"): synthetic pairs (engine/synth), N+1's
// scan moved into a frame of its own (a turn of 0/90/180/270° plus up to ±20°, up to 2° of
// tilt, kilometres away), both scans analysed, N+1 seated on N. Against the truth: the seated
// in-plane corner errors (the 2-D least-squares fit of the truth corners, turn found by
// exhaustive search) and the corner correspondence (with the design x hints and without);
// the lean, each face's perpendicularity, the contact and flatness as measured (their truths
// come with the synthetic generator's seated truth); and the cost of seating against the two
// analyses (CPU time). The sections: the synthetic one (symmetric under a half turn), sharp and
// chamfered, the same with its chamber walls 300 mm off centre, and a square one (8.4 m) with
// and without the offset; without hints the symmetric ones must be reported ambiguous and the
// others come out right. Then the truth cases (SynthPair::seated): both scans in frames of their
// own (ownFrames), a 0.5 mrad tilt injected on N's upper face, with a warp and a twist, and one
// pair with dense faces; lean, perpendicularity, gap-map cells and contact ratio against truth.
// Usage: seating_bench [POINTS=1000000] [SEED=1] [THREADS=2] [DENSE_POINTS=4000000]
//        [truth-only | SCENARIO] (one scenario of the first table, e.g. square+300, alone)
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/CloudMotion.h"
#include "engine/core/Error.h"
#include "engine/core/Statistics.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/engine/assembly/SynthTruth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace towerscan::engine;

/// Process CPU time (every thread), ms: the machine is shared, so wall time is noisy.
double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

/// Least-squares quadratic (1, x, y, xy, x², y²) through the truth cells' gaps, N's truth plan
/// frame: the gap field of planes, warps (bilinear) and a small twist is such a quadratic, so
/// it reads the truth at any point; the rms of the fit over the cells shows that it does.
struct GapField {
  Eigen::Matrix<double, 6, 1> c = Eigen::Matrix<double, 6, 1>::Zero();
  double fit_rms_mm = 0.0;
  static Eigen::Matrix<double, 6, 1> row(const Eigen::Vector2d& p) {
    const double x = p.x() * 1e-3;
    const double y = p.y() * 1e-3;
    return (Eigen::Matrix<double, 6, 1>() << 1.0, x, y, x * y, x * x, y * y).finished();
  }
  [[nodiscard]] double at(const Eigen::Vector2d& p) const { return c.dot(row(p)); }
};

GapField fitGapField(const SeatedTruth& truth) {
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& cell : truth.cells) {
    const auto r = GapField::row(cell.centre_plan_mm);
    a += cell.overlap_mm2 * r * r.transpose();
    b += cell.overlap_mm2 * r * cell.gap_mm;
  }
  GapField field;
  field.c = a.ldlt().solve(b);
  double ss = 0.0;
  for (const auto& cell : truth.cells)
    ss += std::pow(field.at(cell.centre_plan_mm) - cell.gap_mm, 2);
  field.fit_rms_mm =
      std::sqrt(ss / static_cast<double>(std::max<std::size_t>(1, truth.cells.size())));
  return field;
}

std::size_t nearest(const std::array<Eigen::Vector3d, 4>& corners, const Eigen::Vector3d& at) {
  std::size_t best = 0;
  for (std::size_t t = 1; t < 4; ++t)
    if ((corners[t] - at).norm() < (corners[best] - at).norm()) best = t;
  return best;
}

/// The stacked pair's truth, by where the corners are rather than by their names (a square
/// face names its corners from whichever side measures longer): for each of N's analysed
/// corners, N+1's truth corner on it and the seated in-plane residual there, along the
/// analysed face's plan x and y (2-D least squares of the truth corners, exhaustive turn).
struct StackTruth {
  std::array<Eigen::Vector3d, 4> partner{};
  std::array<Eigen::Vector2d, 4> in_plane{};
};

StackTruth stackTruth(const SynthPair& pair, const FaceAnalysis& upper) {
  const FaceFrame& f = pair.upper.face.frame;
  std::array<Eigen::Vector2d, 4> base;
  std::array<Eigen::Vector2d, 4> next;
  std::array<Eigen::Vector3d, 4> next_scan;
  for (std::size_t t = 0; t < 4; ++t) {
    next_scan[t] =
        pair.lower.face
            .corners_mm[nearest(pair.lower.face.corners_mm, pair.upper.face.corners_mm[t])];
    base[t] = f.toPlan(pair.upper.face.corners_mm[t]);
    next[t] = f.toPlan(next_scan[t]);
  }
  const auto residuals = fixture::leastSquaresResiduals(next, base, 100000, 1e-7);
  StackTruth out;
  for (std::size_t j = 0; j < 4; ++j) {
    const std::size_t t = nearest(pair.upper.face.corners_mm, upper.corners[j].position_mm);
    out.partner[j] = next_scan[t];
    const Eigen::Vector3d r = residuals[t].x() * f.x_axis + residuals[t].y() * f.y_axis;
    out.in_plane[j] = {r.dot(upper.frame.x_axis), r.dot(upper.frame.y_axis)};
  }
  return out;
}

struct TruthCase {
  const char* name;
  SynthParams synth;
};

/// One truth case; returns false when a figure misses its target.
bool truthCase(const TruthCase& c, const AnalysisParams& params, const Execution& run) {
  const SynthPair pair = synthesizePair(c.synth);
  const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
  const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
  if (!upper.upper || !lower.lower) {
    std::printf("%s: a face was not found\n", c.name);
    return false;
  }
  const AssemblyReport report =
      checkAssembly(*upper.upper, *lower.lower, {}, fixture::pairHints(pair, lower));
  const SeatedTruth& truth = pair.seated;

  double in_plane = 0.0;
  for (std::size_t j = 0; j < 4; ++j) {
    in_plane =
        std::max(in_plane, (report.pairs[j].in_plane_xy_mm - truth.corners[j].in_plane_mm).norm());
  }
  const double lean = std::abs(report.placement.lean_mrad - truth.lean_mrad);
  const double lean_top = std::abs(report.placement.lean_mm_at_top - truth.lean_mm_at_top);
  const double perp_n =
      std::abs(report.joint.upper.perpendicularity_mrad - pair.upper.face.perpendicularity_mrad);
  const double perp_n1 =
      std::abs(report.joint.lower.perpendicularity_mrad - pair.lower.face.perpendicularity_mrad);

  // Gap cells with a verdict against the truth field at the same plan point.
  const GapField field = fitGapField(truth);
  const FaceFrame& engine_plan = upper.upper->frame;
  const FaceFrame& truth_plan = pair.upper.face.frame;
  std::vector<double> cell_errors;
  std::size_t truth_contact_at_cells = 0;
  for (const auto& cell : report.joint.gap_map) {
    if (!cell.has_verdict) continue;
    const double expected = field.at(truth_plan.toPlan(engine_plan.toScan(cell.plan_mm)));
    cell_errors.push_back(std::abs(cell.gap_mm - expected));
    if (expected <= truth.contact_gap_mm) ++truth_contact_at_cells;
  }
  const double contact_points =
      100.0 * std::abs(report.joint.contact_ratio - truth.contact_ratio_cells);
  const bool ok = in_plane <= 0.5 && lean <= 0.05 && perp_n <= 0.05 &&
                  quantile(cell_errors, 0.95) <= 0.1 && contact_points <= 2.0;
  std::printf(
      "%-12s %9.3f %6.4f/%6.4f %7.4f %6.4f/%6.4f %7.4f %6.4f/%6.4f %7.4f %6.3f/%6.3f %5zu/%-5zu "
      "%6.3f %6.3f %6.3f %6.3f/%6.3f/%6.3f %6.2f %s\n",
      c.name, in_plane, report.placement.lean_mrad, truth.lean_mrad, lean,
      report.joint.upper.perpendicularity_mrad, pair.upper.face.perpendicularity_mrad, perp_n,
      report.joint.lower.perpendicularity_mrad, pair.lower.face.perpendicularity_mrad, perp_n1,
      report.placement.lean_mm_at_top, truth.lean_mm_at_top, cell_errors.size(),
      report.joint.gap_map.size(), quantile(cell_errors, 0.5), quantile(cell_errors, 0.95),
      quantile(cell_errors, 1.0), report.joint.contact_ratio, truth.contact_ratio_cells,
      cell_errors.empty()
          ? 0.0
          : static_cast<double>(truth_contact_at_cells) / static_cast<double>(cell_errors.size()),
      contact_points, ok ? "met" : "MISSED");
  std::printf(
      "             lean at top |d| %.3f mm (height %.0f mm); truth gap field fit rms %.4f mm over "
      "%zu cells; "
      "truth gaps %.3f..%.3f mm; truth rest margin %.0f mm%s; rest %s (facet cells %.1f sigma "
      "below plane on plane); field model degree %d, scatter %.3f mm, %zu of %zu cells as "
      "measured\n",
      lean_top, report.placement.lean_height_mm, field.fit_rms_mm, truth.cells.size(),
      truth.min_gap_mm, truth.max_gap_mm, truth.rest_margin_mm, truth.rocking ? " (rocking)" : "",
      report.joint.rest == RestKind::Facet ? "on the facet" : "plane on plane",
      report.joint.rest_depth_sigmas, report.joint.field_model.degree,
      report.joint.field_model.scatter_mm, report.joint.field_model.cells_as_measured,
      report.joint.field_model.cells_fitted);
  return ok;
}

void truthCases(std::size_t points, std::size_t dense_points, std::uint64_t seed,
                const AnalysisParams& params, const Execution& run) {
  SynthParams base;
  base.points = points;
  base.seed = seed;
  base.threads = run.threads;
  base = ownFrames(base, seed);
  base.upper_face_tilt_mrad = 0.5;
  base.upper_face_tilt_azimuth_deg = 30.0;
  SynthParams warp = base;
  warp.upper_face_warp_mm = 0.4;
  warp.lower_face_warp_mm = -0.3;
  SynthParams twist = base;
  twist.twist_deg = 0.3;
  SynthParams dense = denseFaces(base);
  dense.points = dense_points;
  SynthParams dense_warp = denseFaces(warp);
  dense_warp.points = dense_points;
  std::printf(
      "\ntruth (SynthPair::seated), own frames, N's upper face tilted 0.5 mrad; |d| against "
      "targets: in-plane 0.5 mm, lean 0.05 mrad, perpendicularity 0.05 mrad, gap cells 0.1 mm "
      "(95th percentile of cells with a verdict), contact ratio 2 points\n");
  std::printf("%-12s %9s %13s %7s %13s %7s %13s %7s %13s %11s %6s %6s %6s %20s %6s\n", "case",
              "dinpl_mm", "lean got/tru", "|d|", "perpN got/tru", "|d|", "perpN1 g/tru", "|d|",
              "lean_top g/t", "verdict/all", "gap50", "gap95", "gapmax", "contact got/tru/@cel",
              "dpts");
  bool all = true;
  for (const TruthCase& c :
       {TruthCase{"tilt 1M", base}, TruthCase{"warp 1M", warp}, TruthCase{"twist 1M", twist},
        TruthCase{"dense tilt", dense}, TruthCase{"dense warp", dense_warp}}) {
    try {
      all = truthCase(c, params, run) && all;
    } catch (const Error& e) {
      std::printf("%-12s refused: %s\n", c.name, e.what());
      all = false;
    }
  }
  std::printf("truth cases: %s\n",
              all ? "every figure within its target" : "a figure MISSED its target");
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t points = argc > 1 ? std::stoul(argv[1]) : 1'000'000;
  const std::uint64_t seed = argc > 2 ? std::stoull(argv[2]) : 1;
  const int threads = argc > 3 ? std::stoi(argv[3]) : 2;
  const std::size_t dense_points = argc > 4 ? std::stoul(argv[4]) : 4'000'000;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);

  const AnalysisParams params;
  const Execution run{.threads = threads};
  const std::string only = argc > 5 ? argv[5] : "";
  if (only == "truth-only") {
    truthCases(points, dense_points, seed, params, run);
    return 0;
  }
  std::printf("seating_bench: %zu points per scan, seed %llu, %d threads\n", points,
              static_cast<unsigned long long>(seed), threads);
  std::printf("%-9s %5s %9s %9s %7s %13s %9s %9s %9s %8s %8s\n", "scenario", "turn", "dinpl_mm",
              "gap_mm", "hinted", "blind/margin", "lean_mrad", "perp_N", "perp_N1", "seat_ms",
              "cpu share");
  double worst_in_plane = 0.0;
  double worst_share = 0.0;
  bool all_right = true;
  bool blind_ok = true;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> yaw(-20.0, 20.0);
  std::uniform_real_distribution<double> tilt(0.0, 2.0);
  std::uniform_real_distribution<double> km(-5e6, 5e6);
  // Without hints the symmetric sections must come out ambiguous, the others right.
  struct Scenario {
    const char* name;
    bool chamfered;
    double wall_offset_mm;
    bool square;
  };
  for (const Scenario& sc :
       {Scenario{"sharp", false, 0.0, false}, Scenario{"chamfer", true, 0.0, false},
        Scenario{"wall+300", false, 300.0, false}, Scenario{"chamf+300", true, 300.0, false},
        Scenario{"square", false, 0.0, true}, Scenario{"square+300", false, 300.0, true}}) {
    if (!only.empty() && only != sc.name) {
      // The same motions for the scenarios run as without the filter.
      for (int draw = 0; draw < 4; ++draw) {
        (void)yaw(rng);
        (void)tilt(rng);
        for (int k = 0; k < 3; ++k) (void)km(rng);
      }
      continue;
    }
    SynthParams synth;
    synth.points = points;
    synth.seed = seed;
    if (sc.chamfered) synth = chamferedTurnedTiltedOffset(synth);
    synth.chamber_wall_offset_mm = sc.wall_offset_mm;
    if (sc.square) synth.length_mm = synth.width_mm;
    const SynthPair pair = synthesizePair(synth);
    const double upper_cpu = cpuMs();
    const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
    const double upper_ms = cpuMs() - upper_cpu;
    if (!upper.upper) {
      std::printf("%s: N's upper face not found\n", sc.name);
      return 1;
    }
    const StackTruth expected = stackTruth(pair, *upper.upper);
    const Eigen::Vector3d design_x = pair.design_to_scan.linear() * Eigen::Vector3d::UnitX();
    for (const double turn : {0.0, 90.0, 180.0, 270.0}) {
      Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
      motion.rotate(Eigen::AngleAxisd((turn + yaw(rng)) * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
      motion.rotate(
          Eigen::AngleAxisd(tilt(rng) * M_PI / 180.0, Eigen::Vector3d(1.0, 0.3, 0.0).normalized()));
      motion.pretranslate(Eigen::Vector3d(km(rng), km(rng), 0.01 * km(rng)));
      const Cloud moved_lower = moved(pair.lower.cloud, motion);
      const double lower_cpu = cpuMs();
      const ScanAnalysis lower = analyzeScan(moved_lower, params, run);
      const double lower_ms = cpuMs() - lower_cpu;
      if (!lower.lower) {
        std::printf("turn %.0f: N+1's lower face not found\n", turn);
        return 1;
      }
      AssemblyContext hints;
      hints.upper_design_x = design_x;
      hints.lower_design_x = Eigen::Vector3d(motion.linear() * design_x);
      const double seat_cpu = cpuMs();
      const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, {}, hints);
      const double seat_ms = cpuMs() - seat_cpu;
      const AssemblyReport blind = checkAssembly(*upper.upper, *lower.lower, {});
      double d_in_plane = 0.0;
      double d_gap = 0.0;
      bool right = true;
      bool blind_right = true;
      for (std::size_t j = 0; j < 4; ++j) {
        const auto& p = report.pairs[j];
        d_in_plane = std::max(d_in_plane, (p.in_plane_xy_mm - expected.in_plane[j]).norm());
        d_gap = std::max(d_gap, std::abs(p.gap_mm));
        const auto corner_back = [&](const CornerPair& q) {
          return motion.inverse() *
                 lower.lower->corners[static_cast<std::size_t>(q.lower_corner)].position_mm;
        };
        right = right && (corner_back(p) - expected.partner[j]).norm() < 100.0;
        blind_right =
            blind_right && (corner_back(blind.pairs[j]) - expected.partner[j]).norm() < 100.0;
      }
      all_right = all_right && right;
      const double lean = report.placement.lean_mrad;
      const double share = seat_ms / (upper_ms + lower_ms + seat_ms);
      worst_in_plane = std::max(worst_in_plane, d_in_plane);
      worst_share = std::max(worst_share, share);
      const bool ambiguous = blind.placement.orientation.ambiguous;
      const char* blind_text = ambiguous ? "ambig" : blind_right ? "right" : "WRONG";
      const bool symmetric = sc.wall_offset_mm == 0.0;
      blind_ok = blind_ok && (symmetric ? ambiguous : (!ambiguous && blind_right));
      std::printf("%-10s %4.0f %9.3f %9.3f %7s %6s/%6.1f %9.4f %9.4f %9.4f %8.1f %7.2f%%\n",
                  sc.name, turn, d_in_plane, d_gap, right ? "right" : "WRONG", blind_text,
                  blind.placement.orientation.margin, lean,
                  report.joint.upper.perpendicularity_mrad,
                  report.joint.lower.perpendicularity_mrad, seat_ms, 100.0 * share);
      std::printf(
          "          contact %.3f of %zu cells (%zu without verdict), wedge %.4f mrad, "
          "flatness N %.3f mm rms, N+1 %.3f mm rms\n",
          report.joint.contact_ratio, report.joint.cells_with_verdict,
          report.joint.cells_without_verdict, report.joint.wedge_mrad,
          report.joint.upper.flatness_rms_mm, report.joint.lower.flatness_rms_mm);
    }
  }
  std::printf(
      "worst: in-plane %.3f mm from truth (target 0.5), seating %.2f%% of a check's CPU time "
      "(target 10%%), correspondence with hints %s, without hints %s\n",
      worst_in_plane, 100.0 * worst_share, all_right ? "right on every pair" : "WRONG",
      blind_ok ? "right on every asymmetric pair, ambiguous on every symmetric one" : "MISSED");
  if (only.empty()) truthCases(points, dense_points, seed, params, run);
  return 0;
}
