// Erection figures for docs/ACCURACY.md and docs/PERFORMANCE.md ("Erection"): a synthetic
// tower (engine/synth/TowerSynth.h), each scan analysed as it is generated (only the analyses
// are kept), the tower erected with the design x hints of the truth; against the truth: the
// top's axis offset, and each joint's cumulative and joint lean. Then the erection alone
// (the analyses stored, only seating runs), repeated, in CPU time. FACES `dense`: the site's
// dense end faces (SegmentSynth.h, denseFaces: 30 % of the points on the faces).
// Usage: erection_bench [SEGMENTS=30] [POINTS=600000] [NOISE_MM=1] [SEED=1] [THREADS=2] [REPEAT=5]
//        [FACES=sparse|dense]
#include "engine/assembly/Erection.h"
#include "engine/assembly/ErectionCorrections.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/TowerSynth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace {

using namespace towerscan::engine;

double cpuMs() {
  return 1e3 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

}  // namespace

int main(int argc, char** argv) {
  const auto arg = [&](int i, double fallback) {
    return argc > i ? std::strtod(argv[i], nullptr) : fallback;
  };
  TowerSynthParams tower;
  tower.segments = static_cast<std::size_t>(arg(1, 30));
  tower.scan.points = static_cast<std::size_t>(arg(2, 600000));
  tower.scan.noise_mm = arg(3, 1.0);
  tower.scan.seed = static_cast<std::uint64_t>(arg(4, 1));
  const int threads = static_cast<int>(arg(5, 2));
  const int repeat = static_cast<int>(arg(6, 5));
  tower.scan.threads = threads;
  const bool dense = argc > 7 && std::string(argv[7]) == "dense";
  if (dense) tower.scan = denseFaces(tower.scan);
  const AnalysisParams params;
  const Execution run{.threads = threads};

  std::vector<ScanAnalysis> analyses(tower.segments);
  std::vector<std::string> problems(tower.segments);
  const double synth_start = cpuMs();
  const TowerSynthTruth truth = synthesizeTower(tower, [&](std::size_t k, SynthScan&& scan) {
    try {
      analyses[k] = analyzeScan(std::move(scan.cloud), params, run);
    } catch (const std::exception& e) {
      problems[k] = e.what();
    }
  });
  std::printf(
      "tower: %zu segments, %zu points a scan (%s faces), noise %.1f mm, seed %llu: synthesis "
      "and analyses %.1f s CPU\n",
      tower.segments, tower.scan.points, dense ? "dense" : "sparse", tower.scan.noise_mm,
      static_cast<unsigned long long>(tower.scan.seed), (cpuMs() - synth_start) / 1e3);
  for (const auto& w : truth.warnings) std::printf("truth warning: %s\n", w.c_str());

  std::vector<ErectionSegment> segments(tower.segments);
  for (std::size_t k = 0; k < tower.segments; ++k) {
    segments[k].name = "segment_" + std::to_string(k + 1);
    segments[k].order = static_cast<long>(k + 1);
    segments[k].design_x = truth.design_x[k];
    if (problems[k].empty()) {
      segments[k].analysis = &analyses[k];
    } else {
      segments[k].problem = problems[k];
    }
  }
  ErectionResult r = erectTower(segments);
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());

  double worst_lean = 0.0;
  double worst_joint = 0.0;
  double worst_offset = 0.0;
  std::size_t placed = 0;
  std::printf("%6s %10s %18s %18s %12s %12s\n", "joint", "height_mm", "offset got/truth", "",
              "lean err", "joint err");
  for (std::size_t i = 0; i < r.joints.size(); ++i) {
    const ErectionJoint& j = r.joints[i];
    const TowerJointTruth& t = truth.joints[i];
    if (!j.at) {
      if (j.broken.empty()) {
        // Seated on its own above a break: its own lean still compares.
        const double joint = std::abs(j.joint_lean_mrad - t.joint_lean_mrad);
        worst_joint = std::max(worst_joint, joint);
        std::printf("%6zu %48s %12s %12.4f\n", i + 1, "(no tower place: below a break)", "-",
                    joint);
      } else {
        std::printf("%6zu not seated: %s\n", i + 1, j.broken.c_str());
      }
      continue;
    }
    ++placed;
    const double lean = std::abs(j.at->lean_mrad - t.lean_mrad);
    const double joint = std::abs(j.joint_lean_mrad - t.joint_lean_mrad);
    const double offset = (j.at->axis_offset_mm - t.axis_offset_mm).norm();
    worst_lean = std::max(worst_lean, lean);
    worst_joint = std::max(worst_joint, joint);
    worst_offset = std::max(worst_offset, offset);
    std::printf("%6zu %10.0f %8.2f,%8.2f %8.2f,%8.2f %12.4f %12.4f\n", i + 1, j.at->height_mm,
                j.at->axis_offset_mm.x(), j.at->axis_offset_mm.y(), t.axis_offset_mm.x(),
                t.axis_offset_mm.y(), lean, joint);
  }
  std::size_t plane_on_plane = 0;
  for (const ErectionJoint& j : r.joints)
    if (j.rest == RestKind::PlaneOnPlane) ++plane_on_plane;
  std::printf("rests: %zu of %zu joints plane on plane, the others on the facet\n", plane_on_plane,
              r.joints.size());
  if (r.top) {
    const double top = (r.top->point.axis_offset_mm - truth.top.axis_offset_mm).norm();
    std::printf(
        "top at %.0f mm: offset (%.2f, %.2f) mm, truth (%.2f, %.2f) mm: error %.3f mm (target "
        "1 mm: %s); top lean error %.4f mrad\n",
        r.top->point.height_mm, r.top->point.axis_offset_mm.x(), r.top->point.axis_offset_mm.y(),
        truth.top.axis_offset_mm.x(), truth.top.axis_offset_mm.y(), top,
        top <= 1.0 ? "met" : "missed", std::abs(r.top->point.lean_mrad - truth.top.lean_mrad));
  } else {
    std::printf("top: unknown (the chain is broken)\n");
  }
  std::printf(
      "%zu of %zu joints placed; worst lean error %.4f mrad cumulative (placed), %.4f mrad per "
      "joint (every seated one; target 0.05: %s); worst joint offset error %.3f mm\n",
      placed, r.joints.size(), worst_lean, worst_joint,
      std::max(worst_lean, worst_joint) <= 0.05 ? "met" : "missed", worst_offset);

  // Where the drift comes from: each face's corner centroid against the truth's, and each
  // joint's placement error at the upper segment's top, both in the design frame (x, y) of
  // the segment concerned (design frames stack with the same orientation up the tower).
  std::printf("%6s %18s %18s %22s\n", "seg", "lower face dx,dy", "upper face dx,dy",
              "joint placement dx,dy");
  for (std::size_t k = 0; k < tower.segments; ++k) {
    if (!problems[k].empty()) continue;
    const Eigen::Matrix3d to_design = truth.design_to_scan[k].linear().transpose();
    const auto faceError = [&](const std::optional<FaceAnalysis>& face,
                               const TowerFaceTruth& t) -> Eigen::Vector3d {
      if (!face) return Eigen::Vector3d::Constant(std::nan(""));
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (const auto& q : t.corners_mm) c += 0.25 * q;
      return to_design * (cornerCentroid(*face) - c);
    };
    const Eigen::Vector3d lo = faceError(analyses[k].lower, truth.lower_faces[k]);
    const Eigen::Vector3d up = faceError(analyses[k].upper, truth.upper_faces[k]);
    Eigen::Vector3d place = Eigen::Vector3d::Constant(std::nan(""));
    if (k > 0 && r.joints[k - 1].broken.empty()) {
      const Eigen::Isometry3d want = truth.scan_to_tower[k - 1].inverse() * truth.scan_to_tower[k];
      Eigen::Vector3d top = Eigen::Vector3d::Zero();
      for (const auto& q : truth.upper_faces[k].corners_mm) top += 0.25 * q;
      place = truth.design_to_scan[k - 1].linear().transpose() *
              (r.joints[k - 1].transform * top - want * top);
    }
    // Tilt errors (x, y components, µrad): each face's normal, and the joint's relative
    // rotation against the truth's with the part the two normals explain.
    const auto tiltError = [&](const std::optional<FaceAnalysis>& face,
                               const TowerFaceTruth& t) -> Eigen::Vector2d {
      if (!face) return Eigen::Vector2d::Constant(std::nan(""));
      const Eigen::Vector3d n = face->plane.normal.normalized();
      return 1e6 * (to_design * t.normal.cross(n)).head<2>();
    };
    const Eigen::Vector2d nlo = tiltError(analyses[k].lower, truth.lower_faces[k]);
    const Eigen::Vector2d nup = tiltError(analyses[k].upper, truth.upper_faces[k]);
    Eigen::Vector2d rot = Eigen::Vector2d::Constant(std::nan(""));
    if (k > 0 && r.joints[k - 1].broken.empty()) {
      const Eigen::Matrix3d want =
          (truth.scan_to_tower[k - 1].inverse() * truth.scan_to_tower[k]).linear();
      const Eigen::AngleAxisd e(r.joints[k - 1].transform.linear() * want.transpose());
      rot = 1e6 *
            (truth.design_to_scan[k - 1].linear().transpose() * (e.angle() * e.axis())).head<2>();
    }
    // The segment's axis (the leans are measured with it) against the prism's, design z.
    const Eigen::Vector2d ax = 1e6 * (to_design * analyses[k].axis.normalized()).head<2>();
    std::printf(
        "%6zu %8.3f,%8.3f %8.3f,%8.3f %10.3f,%10.3f | normal urad lo %6.1f,%6.1f up %6.1f,%6.1f "
        "joint rot %6.1f,%6.1f axis %6.1f,%6.1f\n",
        k + 1, lo.x(), lo.y(), up.x(), up.y(), place.x(), place.y(), nlo.x(), nlo.y(), nup.x(),
        nup.y(), rot.x(), rot.y(), ax.x(), ax.y());
  }

  // The same analyses with every joint on its facet (JointParams::plane_rest_sigmas < 0): the
  // rest before the plane-on-plane rule.
  ErectionParams facet_only;
  facet_only.assembly.joint.plane_rest_sigmas = -1.0;
  const ErectionResult f = erectTower(segments, facet_only);
  if (f.top) {
    std::printf("every joint on its facet: top error %.3f mm\n",
                (f.top->point.axis_offset_mm - truth.top.axis_offset_mm).norm());
  }

  double best = 1e300;
  double best_fix = 1e300;
  for (int i = 0; i < repeat; ++i) {
    const double t0 = cpuMs();
    r = erectTower(segments);
    const double t1 = cpuMs();
    const CorrectionResult c = correctTower(segments, r);
    best = std::min(best, t1 - t0);
    best_fix = std::min(best_fix, cpuMs() - t1);
    if (i == 0) {
      std::printf("corrections: %zu joints; tower %s before, %s after\n", c.corrections.size(),
                  r.pass ? "passes" : "fails", c.pass ? "passes" : "fails");
      // What still fails after the fixes, and why (the corrections' own warnings say more).
      for (const ErectionJoint& j : c.joints) {
        if (!j.pass || *j.pass) continue;
        std::printf("  after: joint %zu fails:%s%s%s (corner steps up to %.2f mm)\n", j.lower + 1,
                    j.at && !j.at->vertical_pass ? " verticality" : "",
                    j.step_pass && !*j.step_pass ? " corner steps" : "",
                    j.contact_pass && !*j.contact_pass ? " contact" : "", j.max_corner_step_mm);
      }
      if (c.top && !c.top->point.vertical_pass) std::printf("  after: the top fails verticality\n");
      for (const auto& w : c.warnings) std::printf("  %s\n", w.c_str());
    }
  }
  std::printf(
      "erection of %zu analysed segments: %.1f ms CPU (best of %d; target 1 s: %s), "
      "corrections %.2f ms CPU\n",
      tower.segments, best, repeat, best <= 1000.0 ? "met" : "missed", best_fix);
  return 0;
}
