// Synthetic towers (issue 18; docs/SYNTH.md, "Towers"). Each segment is the generator's exact
// prism (SynthInternal.h) with its axis along the design z, its upper end plane at z = 0 and
// its lower one at z = -height, each plane tilted by a drawn perpendicularity error and warped;
// each is scanned whole (elevated and low stations) in a frame of its own. The erected truth
// chains the generator's seated truth of each joint (seatPair, from the exact geometry) from
// the bottom segment's lower face, which stands level: the same tower frame as Erection.h.
#include "engine/synth/TowerSynth.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/synth/SynthInternal.h"

#include <cmath>
#include <string>

namespace towerscan::engine {
namespace {

using namespace synth;

void require(bool ok, const std::string& message) {
  if (!ok) throw Error(kStage, message);
}

void validateTower(const TowerSynthParams& t) {
  const SynthParams& p = t.scan;
  require(t.segments >= 2 && t.segments <= 200, "a tower needs 2 to 200 segments");
  require(p.points >= 1000 && p.points <= 200'000'000, "points must be 1000 to 2e8 a scan");
  require(p.width_mm > 0.0 && p.length_mm >= p.width_mm && p.height_mm > 0.0,
          "the section needs length_mm >= width_mm > 0 and height_mm > 0");
  require(p.noise_mm >= 0.0 && p.noise_mm <= 100.0, "noise_mm must be in [0, 100]");
  require(t.max_face_tilt_mrad >= 0.0 && t.max_face_tilt_mrad <= 5.0,
          "max_face_tilt_mrad must be in [0, 5]");
  require(t.max_face_warp_mm >= 0.0 && t.max_face_warp_mm <= 10.0,
          "max_face_warp_mm must be in [0, 10]");
  require(t.warp_mismatch_mm >= 0.0 && t.warp_mismatch_mm <= 10.0,
          "warp_mismatch_mm must be in [0, 10]");
  require(t.corner_deviation_mm >= 0.0 && t.corner_deviation_mm <= 20.0,
          "corner_deviation_mm must be in [0, 20]");
  require(p.threads >= 1, "threads must be at least 1");
}

/// Turns the plane's up normal by `mrad` towards the design azimuth.
void tilt(EndPlane& plane, const TowerFaceTruth& face) {
  const double slope = std::tan(face.tilt_mrad * 1e-3);
  const double azimuth = face.tilt_azimuth_deg * kPi / 180.0;
  plane.gx -= slope * std::cos(azimuth);
  plane.gy -= slope * std::sin(azimuth);
}

Eigen::Isometry3d drawFrame(bool own, Rng& rng) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (!own) return t;
  const double yaw = rng.uniform(0.0, 2.0 * kPi);
  const double tilt_rad = rng.uniform(0.0, 2.0) * kPi / 180.0;
  const Eigen::AngleAxisd about(rng.uniform(0.0, 2.0 * kPi), Vec3::UnitZ());
  t.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * about *
                Eigen::AngleAxisd(tilt_rad, Vec3::UnitX()) * about.inverse())
                   .toRotationMatrix();
  for (int a = 0; a < 2; ++a)
    t.translation()[a] = (rng.uniform() < 0.5 ? -1.0 : 1.0) * rng.uniform(1e6, 5e6);
  t.translation().z() = rng.uniform(-5e4, 5e4);
  return t;
}

/// The plan x of a scan's faces points along +X of the scan (SegmentSynth.cpp, faceTruth).
bool flipped(const Eigen::Isometry3d& design_to_scan) {
  const Vec3 along = design_to_scan.linear() * Vec3::UnitX();
  return along.x() < -1e-9 || (std::abs(along.x()) <= 1e-9 && along.y() < 0.0);
}

Vec3 faceCentroid(const Segment& g, const EndPlane& e) {
  Vec3 c = Vec3::Zero();
  for (const auto& q : g.quad) c += 0.25 * g.on(e, q);
  return c;
}

TowerJointTruth pointAt(const Vec3& tower_mm, const Vec3& axis_tower) {
  TowerJointTruth p;
  p.height_mm = tower_mm.z();
  p.axis_offset_mm = tower_mm.head<2>();
  const Vec3 a = axis_tower.normalized();
  p.lean_mrad = 1e3 * std::atan2(a.head<2>().norm(), a.z());
  p.lean_xy_mrad = 1e3 * a.head<2>() / a.z();
  return p;
}

}  // namespace

TowerSynthTruth synthesizeTower(const TowerSynthParams& params, const TowerScanSink& sink) {
  const Stopwatch watch;
  validateTower(params);
  TowerSynthTruth truth;
  Rng rng(mixSeed(params.scan.seed, 0x70e));
  const std::size_t n = params.segments;

  // The faces: each joint's two warps mate within the mismatch; the foundation face is flat.
  truth.lower_faces.resize(n);
  truth.upper_faces.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    for (TowerFaceTruth* f : {&truth.lower_faces[k], &truth.upper_faces[k]}) {
      f->tilt_mrad = rng.uniform(0.0, params.max_face_tilt_mrad);
      f->tilt_azimuth_deg = rng.uniform(0.0, 360.0);
    }
    truth.upper_faces[k].warp_mm = rng.uniform(-params.max_face_warp_mm, params.max_face_warp_mm);
    if (k > 0) {
      truth.lower_faces[k].warp_mm = -truth.upper_faces[k - 1].warp_mm +
                                     rng.uniform(-params.warp_mismatch_mm, params.warp_mismatch_mm);
    }
  }

  Segment below;
  Eigen::Isometry3d below_to_scan = Eigen::Isometry3d::Identity();
  for (std::size_t k = 0; k < n; ++k) {
    SynthParams p = params.scan;
    p.seed = mixSeed(params.scan.seed, 0x5e6, k);
    p.both_faces = true;
    p.upper_lying = p.lower_lying = false;
    p.upper_face_warp_mm = truth.upper_faces[k].warp_mm;
    p.lower_face_warp_mm = truth.lower_faces[k].warp_mm;

    Segment g;
    g.quad = nominalQuad(p);
    const double d = params.corner_deviation_mm;
    for (auto& q : g.quad) q += Vec2(rng.uniform(-d, d), rng.uniform(-d, d));
    g.upper = {0.0, 0.0, 0.0};
    g.lower = {-p.height_mm, 0.0, 0.0};
    tilt(g.upper, truth.upper_faces[k]);
    tilt(g.lower, truth.lower_faces[k]);
    g.section = buildSection(g.quad, p);
    const Eigen::Isometry3d to_scan = drawFrame(params.own_frames, rng);
    for (std::size_t c = 0; c < 4; ++c) {
      truth.lower_faces[k].corners_mm[c] = to_scan * g.on(g.lower, g.quad[c]);
      truth.upper_faces[k].corners_mm[c] = to_scan * g.on(g.upper, g.quad[c]);
    }
    truth.lower_faces[k].normal = to_scan.linear() * g.lower.upNormal();
    truth.upper_faces[k].normal = to_scan.linear() * g.upper.upNormal();
    truth.design_to_scan.push_back(to_scan);
    truth.design_x.emplace_back(to_scan.linear() * Vec3::UnitX());

    if (k == 0) {
      // The tower frame: the bottom's lower face (Erection.h, towerFrameOf).
      const Vec3 z = to_scan.linear() * g.lower.upNormal();
      Vec3 x = to_scan.linear() * Vec3::UnitX() * (flipped(to_scan) ? -1.0 : 1.0);
      x = (x - x.dot(z) * z).normalized();
      Eigen::Matrix3d axes;
      axes.col(0) = x;
      axes.col(1) = z.cross(x);
      axes.col(2) = z;
      Eigen::Isometry3d to_tower = Eigen::Isometry3d::Identity();
      to_tower.linear() = axes.transpose();
      to_tower.translation() = -(axes.transpose() * (to_scan * faceCentroid(g, g.lower)));
      truth.scan_to_tower.push_back(to_tower);
    } else {
      SynthParams joint = p;
      joint.upper_face_warp_mm = truth.upper_faces[k - 1].warp_mm;
      joint.lower_face_warp_mm = truth.lower_faces[k].warp_mm;
      const SeatedTruth seated = seatPair(below, g, joint, below_to_scan, to_scan,
                                          flipped(below_to_scan), flipped(to_scan));
      if (seated.rocking) {
        truth.warnings.push_back("joint " + std::to_string(k) +
                                 ": the seated truth rocks on a hull edge (averaged facets)");
      }
      truth.scan_to_tower.push_back(truth.scan_to_tower[k - 1] * seated.lower_to_upper);
      TowerJointTruth j =
          pointAt(truth.scan_to_tower[k - 1] * (below_to_scan * faceCentroid(below, below.upper)),
                  truth.scan_to_tower[k].linear() * (to_scan.linear() * g.axis()));
      j.joint_lean_mrad = seated.lean_mrad;
      truth.joints.push_back(j);
    }

    Rng scene_rng(mixSeed(p.seed, 0x5ce));
    Scene scene = buildScene(g, true, p, scene_rng);
    for (Patch& patch : scene.patches) {
      if (patch.kind == SynthSurface::EndFace)
        patch.warp_mm = patch.normal.z() > 0.0 ? p.upper_face_warp_mm : p.lower_face_warp_mm;
    }
    SynthScan scan = generateScan(scene, p, to_scan, Vec3(0.0, 0.0, -0.5 * p.height_mm), 11);
    scan.design_to_scan = to_scan;
    sink(k, std::move(scan));
    below = std::move(g);
    below_to_scan = to_scan;
  }
  truth.top =
      pointAt(truth.scan_to_tower[n - 1] * (below_to_scan * faceCentroid(below, below.upper)),
              truth.scan_to_tower[n - 1].linear() * (below_to_scan.linear() * below.axis()));
  truth.elapsed_ms = watch.elapsedMs();
  return truth;
}

}  // namespace towerscan::engine
