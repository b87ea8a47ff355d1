// Synthetic scans of two stacked tower segments (issue 2 §4; model in docs/SYNTH.md).
// The scene follows the scanning setup of the improved alpha-shape paper
// (improved-alpha-shape-tower-sections, §2 and §4.1): a 12.6 × 8.4 × 6 m multi-cell
// steel box on four corner supports at most 1 m high, four stations around it, point
// spacing of about 2 mm near a station, ±1–2 mm range noise and 5–8 % outliers.
//
// Each segment is an exact prism: a plan section (a deviated quadrilateral, optionally
// chamfered, with its plate ring, chamber walls and ribs) swept along a slightly leaning
// axis and cut by two slightly tilted end planes. Every surface is therefore planar, and
// a truth corner (the intersection of two outer side planes with an end plane) is exact.
//
// This file draws the segments' deviations and computes the truth; the parts are
// SynthSection.cpp, SynthScene.cpp and SynthSampling.cpp (shared types in SynthInternal.h).

#include "engine/synth/SegmentSynth.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/synth/SynthInternal.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace towerscan::engine {
namespace {

using namespace synth;

FaceTruth faceTruth(const Segment& g, FaceSide side, const Eigen::Isometry3d& to_scan, bool flip) {
  FaceTruth truth;
  truth.side = side;
  const EndPlane& plane = side == FaceSide::Upper ? g.upper : g.lower;
  const Eigen::Matrix3d rotation = to_scan.linear();
  const Vec3 z = rotation * plane.upNormal();
  const Vec3 along = rotation * Vec3::UnitX();
  Vec3 x = (along - along.dot(z) * z).normalized();
  if (flip) x = -x;
  truth.frame.z_axis = z;
  truth.frame.x_axis = x;
  truth.frame.y_axis = z.cross(x);
  Vec3 centre = Vec3::Zero();
  for (std::size_t c = 0; c < 4; ++c) {
    // Turning the plan frame by 180° renames each corner as the opposite one.
    const std::size_t k = flip ? (c + 2) % 4 : c;
    truth.corners_mm[c] = to_scan * g.on(plane, g.quad[k]);
    centre += 0.25 * truth.corners_mm[c];
  }
  truth.frame.origin_mm = centre;
  truth.plane.normal = side == FaceSide::Upper ? z : Vec3(-z);
  truth.plane.point_mm = centre;
  for (std::size_t c = 0; c < 4; ++c)
    truth.corners_plan_mm[c] = truth.frame.toPlan(truth.corners_mm[c]);
  const auto& outer = g.section.outer;
  const std::size_t n = outer.size();
  truth.outline_plan.is_outer = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = to_scan * g.on(plane, outer[(i + (flip ? n / 2 : 0)) % n]);
    truth.outline_mm.push_back(v);
    truth.outline_plan.vertices_mm.push_back(truth.frame.toPlan(v));
  }
  const auto& c = truth.corners_mm;
  truth.length_mm = 0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm());
  truth.width_mm = 0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm());

  const Vec3 axis = g.axis().normalized();
  const Vec3 normal = plane.upNormal();
  truth.axis = rotation * axis;
  truth.perpendicularity_mrad = 1e3 * std::atan2(axis.cross(normal).norm(), axis.dot(normal));
  const Vec3 towards = normal - normal.dot(axis) * axis;
  if (towards.norm() > 1e-15) {
    double lo = 1e300;
    double hi = -1e300;
    for (const auto& q : outer) {
      const double at = g.on(plane, q).dot(towards.normalized());
      lo = std::min(lo, at);
      hi = std::max(hi, at);
    }
    truth.perpendicularity_mm = std::tan(truth.perpendicularity_mrad * 1e-3) * (hi - lo);
  }
  for (const auto& q : g.section.steel) {
    double twice = 0.0;
    for (std::size_t i = 0; i < 4; ++i) twice += cross2(q[i], q[(i + 1) % 4]);
    truth.steel_area_mm2 += 0.5 * std::abs(twice);
  }
  return truth;
}

/// Turns the end plane's up normal by `mrad` towards the design azimuth.
void tiltPlane(EndPlane& plane, double mrad, double azimuth_deg) {
  const double slope = std::tan(mrad * 1e-3);
  const double azimuth = azimuth_deg * kPi / 180.0;
  plane.gx -= slope * std::cos(azimuth);
  plane.gy -= slope * std::sin(azimuth);
}

/// Turns the whole segment by `deg` about the design z axis.
void turnSegment(Segment& g, double deg) {
  const Eigen::Rotation2Dd turn(deg * kPi / 180.0);
  for (auto& q : g.quad) q = turn * q;
  g.lean = turn * g.lean;
  for (EndPlane* plane : {&g.lower, &g.upper}) {
    const Vec2 slope = turn * Vec2(plane->gx, plane->gy);
    plane->gx = slope.x();
    plane->gy = slope.y();
  }
}

Eigen::Isometry3d frameTransform(const SynthFrame& f) {
  const double to_rad = kPi / 180.0;
  const Eigen::Matrix3d about =
      Eigen::AngleAxisd(f.tilt_azimuth_deg * to_rad, Vec3::UnitZ()).matrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(f.yaw_deg * to_rad, Vec3::UnitZ()).matrix() * about *
               Eigen::AngleAxisd(f.tilt_deg * to_rad, Vec3::UnitX()).matrix() * about.transpose();
  t.translation() = f.offset_mm;
  return t;
}

bool validFrame(const std::optional<SynthFrame>& f) {
  return !f || (std::isfinite(f->yaw_deg) && std::isfinite(f->tilt_deg) &&
                std::isfinite(f->tilt_azimuth_deg) && f->offset_mm.allFinite() &&
                std::abs(f->tilt_deg) <= 90.0 && f->offset_mm.cwiseAbs().maxCoeff() <= 1e9);
}

/// Names the corners so that the plan x axis points along +X of the scan (+Y on a tie).
bool flipsNames(const Eigen::Isometry3d& design_to_scan) {
  const Vec3 along = design_to_scan.linear() * Vec3::UnitX();
  return along.x() < -1e-9 || (std::abs(along.x()) <= 1e-9 && along.y() < 0.0);
}

void validate(const SynthParams& p) {
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw Error(kStage, message);
  };
  require(p.points >= 1000, "points must be at least 1000");
  require(p.points <= 2'000'000'000, "points must be at most 2e9");
  require(p.width_mm > 0.0 && p.length_mm >= p.width_mm,
          "the section needs length_mm >= width_mm > 0 (x runs along the longer side)");
  require(p.height_mm > 0.0, "height_mm must be positive");
  require(p.plate_mm > 0.0 && p.plate_mm < p.width_mm / 8.0, "plate_mm must be in (0, width/8)");
  require(p.cells >= 1 && p.cells <= 8, "cells must be 1 to 8");
  require(p.cells == 1 ||
              (p.chamber_wall_mm > 0.0 && p.chamber_wall_mm < p.length_mm / (4.0 * p.cells)),
          "chamber_wall_mm must be positive and small against a cell");
  require(std::isfinite(p.chamber_wall_offset_mm) &&
              (p.cells == 1 ? p.chamber_wall_offset_mm == 0.0
                            : std::abs(p.chamber_wall_offset_mm) <= p.length_mm / (4.0 * p.cells)),
          "chamber_wall_offset_mm must be within ±length/(4 × cells), and 0 with one cell");
  require(p.rib_depth_mm >= 0.0 && p.rib_depth_mm < p.width_mm / 8.0,
          "rib_depth_mm must be in [0, width/8)");
  require(p.rib_depth_mm == 0.0 ||
              (p.rib_thickness_mm > 0.0 && p.rib_spacing_mm > 2.0 * p.rib_thickness_mm),
          "ribs need rib_thickness_mm > 0 and rib_spacing_mm > 2 × rib_thickness_mm");
  require(p.chamfer_mm >= 0.0 && p.chamfer_mm <= p.width_mm / 6.0 &&
              p.chamfer_mm <= p.length_mm / (3.0 * p.cells),
          "chamfer_mm must be in [0, min(width/6, length/(3 × cells))]");
  require(std::isfinite(p.yaw_deg) && std::isfinite(p.tilt_deg) && p.offset_mm.allFinite(),
          "yaw, tilt and offset must be finite");
  require(std::abs(p.tilt_deg) <= 90.0, "tilt_deg must be within ±90");
  require(p.offset_mm.cwiseAbs().maxCoeff() <= 1e9, "offset_mm must be within ±1e9 mm");
  require(p.noise_mm >= 0.0 && p.noise_mm <= 100.0, "noise_mm must be in [0, 100]");
  require(p.outlier_fraction >= 0.0 && p.outlier_fraction <= 0.5, "outliers must be in [0, 0.5]");
  require(p.stations >= 1 && p.stations <= 64, "stations must be 1 to 64");
  require(p.station_standoff_mm >= 1000.0, "station_standoff_mm must be at least 1000");
  require(p.station_rise_mm > 0.0, "station_rise_mm must be positive");
  require(p.registration_mm >= 0.0 && p.registration_mm <= 50.0,
          "registration_mm must be in [0, 50]");
  require(p.handheld_factor >= 1.0 && p.handheld_factor <= 100.0,
          "handheld_factor must be in [1, 100]");
  require(p.support_height_mm >= 100.0 && p.support_height_mm <= 1000.0,
          "support_height_mm must be in [100, 1000]");
  require(p.support_size_mm >= 300.0 && p.support_size_mm <= p.width_mm / 4.0,
          "support_size_mm must be in [300, width/4]");
  require(p.low_station_height_mm > 0.0 && p.low_station_height_mm < p.support_height_mm - 50.0,
          "low_station_height_mm must be positive and at least 50 mm below the supports' top");
  require(p.ground_margin_mm >= p.station_standoff_mm + 1000.0,
          "ground_margin_mm must exceed station_standoff_mm by 1000");
  require(p.clutter_objects >= 0 && p.clutter_objects <= 26, "clutter_objects must be 0 to 26");
  require(p.upper_deviation_mm >= 0.0 && p.upper_deviation_mm <= 50.0,
          "upper_deviation_mm must be in [0, 50]");
  require(p.next_min_error_mm >= 0.0 && p.next_min_error_mm <= p.next_max_error_mm &&
              p.next_max_error_mm <= 300.0,
          "need 0 <= next_min_error_mm <= next_max_error_mm <= 300");
  require(p.next_max_error_mm > 0.0 || p.next_min_error_mm == 0.0,
          "next_min_error_mm must be 0 when next_max_error_mm is 0");
  require(p.face_share >= 0.0 && p.face_share <= 0.6, "face_share must be in [0, 0.6]");
  require(p.face_share + p.outlier_fraction <= 0.9,
          "face_share + outlier_fraction must leave 10 % of the points for the rest of the scene");
  require(p.mixed_pixel_share >= 0.0 && p.mixed_pixel_share <= 0.2,
          "mixed_pixel_share must be in [0, 0.2]");
  require(p.mixed_pixel_share == 0.0 || p.face_share > 0.0,
          "mixed_pixel_share needs dense faces (face_share > 0)");
  require(validFrame(p.upper_frame) && validFrame(p.lower_frame),
          "upper_frame and lower_frame need finite values, tilt within ±90 and offsets within "
          "±1e9 mm");
  for (const double mrad : {p.upper_face_tilt_mrad, p.lower_face_tilt_mrad}) {
    require(std::isfinite(mrad) && std::abs(mrad) <= 50.0, "face tilts must be within ±50 mrad");
  }
  require(
      std::isfinite(p.upper_face_tilt_azimuth_deg) && std::isfinite(p.lower_face_tilt_azimuth_deg),
      "face tilt azimuths must be finite");
  for (const double warp : {p.upper_face_warp_mm, p.lower_face_warp_mm}) {
    require(std::isfinite(warp) && std::abs(warp) <= 20.0, "face warps must be within ±20 mm");
  }
  require(std::isfinite(p.twist_deg) && std::abs(p.twist_deg) <= 5.0,
          "twist_deg must be within ±5");
  require(p.gap_cell_mm >= 10.0 && p.gap_cell_mm <= 1000.0, "gap_cell_mm must be in [10, 1000]");
  require(p.contact_gap_mm >= 0.0 && p.contact_gap_mm <= 50.0, "contact_gap_mm must be in [0, 50]");
  require(p.threads >= 1, "threads must be at least 1");
}

/// Segment N: small deviations of its section, lean and end planes.
Segment drawSegmentN(const SynthParams& p, Rng& rng) {
  Segment g;
  const double d = p.upper_deviation_mm;
  g.quad = nominalQuad(p);
  for (auto& q : g.quad) q += Vec2(rng.uniform(-d, d), rng.uniform(-d, d));
  g.lean = Vec2(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)) * d / p.height_mm;
  g.upper = {rng.uniform(-0.5, 0.5) * d, rng.uniform(-0.25, 0.25) * d / (0.5 * p.length_mm),
             rng.uniform(-0.25, 0.25) * d / (0.5 * p.width_mm)};
  g.lower = {-p.height_mm + rng.uniform(-d, d), rng.uniform(-0.5, 0.5) * d / p.length_mm,
             rng.uniform(-0.5, 0.5) * d / p.width_mm};
  return g;
}

/// Segment N+1: a rigid twist and offset of the whole segment, out-of-square, per-corner
/// errors, lean and a tilted lower face, all scaled by the largest allowed corner error.
Segment drawSegmentNext(const SynthParams& p, Rng& rng) {
  Segment g;
  g.quad = nominalQuad(p);
  g.upper = {p.height_mm, 0.0, 0.0};
  const double a = p.next_max_error_mm;
  if (a == 0.0) return g;
  const double half_diagonal = 0.5 * std::hypot(p.length_mm, p.width_mm);
  const double twist = rng.uniform(-0.3, 0.3) * a / half_diagonal;
  const double shear = rng.uniform(-0.15, 0.15) * a / p.width_mm;
  const double shift = rng.uniform(0.0, 0.35) * a;
  const double heading = rng.uniform(0.0, 2.0 * kPi);
  const Eigen::Rotation2Dd turn(twist);
  for (auto& q : g.quad) {
    const Vec2 sheared(q.x() + shear * q.y(), q.y());
    q = turn * sheared + shift * Vec2(std::cos(heading), std::sin(heading)) +
        Vec2(rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15)) * a;
  }
  g.lean = Vec2(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)) * a / p.height_mm;
  g.lower = {rng.uniform(-0.1, 0.1) * a, rng.uniform(-0.05, 0.05) * a / (0.5 * p.length_mm),
             rng.uniform(-0.05, 0.05) * a / (0.5 * p.width_mm)};
  g.upper = {p.height_mm + rng.uniform(-0.1, 0.1) * a, 0.0, 0.0};
  return g;
}

}  // namespace

SynthParams chamferedTurnedTiltedOffset(SynthParams params) {
  params.chamfer_mm = 250.0;
  params.yaw_deg = 12.0;
  params.tilt_deg = 0.4;
  params.offset_mm = {2.5e6, 1.1e6, 3e4};
  return params;
}

SynthParams denseFaces(SynthParams params) {
  params.face_share = 0.3;
  params.mixed_pixel_share = 0.02;
  return params;
}

SynthParams ownFrames(SynthParams params, std::uint64_t seed) {
  Rng rng(mixSeed(seed, 0xf4a));
  auto draw = [&rng] {
    SynthFrame f;
    f.yaw_deg = rng.uniform(0.0, 360.0);
    f.tilt_deg = rng.uniform(0.0, 2.0);
    f.tilt_azimuth_deg = rng.uniform(0.0, 360.0);
    for (int a = 0; a < 2; ++a) {
      f.offset_mm[a] = (rng.uniform() < 0.5 ? -1.0 : 1.0) * rng.uniform(1e6, 5e6);
    }
    f.offset_mm.z() = rng.uniform(-5e4, 5e4);
    return f;
  };
  params.upper_frame = draw();
  params.lower_frame = draw();
  return params;
}

SynthPair synthesizePair(const SynthParams& params) {
  const Stopwatch watch;
  validate(params);
  SynthPair pair;

  Rng shape_rng(mixSeed(params.seed, 0x5e9));
  Segment n = drawSegmentN(params, shape_rng);
  Segment next;
  for (int attempt = 0;; ++attempt) {
    if (attempt == 10000) {
      throw Error(kStage,
                  "cannot draw corner errors within [next_min_error_mm, next_max_error_mm]");
    }
    next = drawSegmentNext(params, shape_rng);
    if (params.next_max_error_mm == 0.0) break;
    bool ok = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const double e = (next.on(next.lower, next.quad[k]) - n.on(n.upper, n.quad[k])).norm();
      ok = ok && e >= params.next_min_error_mm && e <= params.next_max_error_mm;
    }
    if (ok) break;
  }
  tiltPlane(n.upper, params.upper_face_tilt_mrad, params.upper_face_tilt_azimuth_deg);
  tiltPlane(next.lower, params.lower_face_tilt_mrad, params.lower_face_tilt_azimuth_deg);
  if (params.twist_deg != 0.0) turnSegment(next, params.twist_deg);
  n.section = buildSection(n.quad, params);
  next.section = buildSection(next.quad, params);

  const double to_rad = kPi / 180.0;
  Eigen::Isometry3d to_scan = Eigen::Isometry3d::Identity();
  to_scan.linear() = (Eigen::AngleAxisd(params.yaw_deg * to_rad, Vec3::UnitZ()) *
                      Eigen::AngleAxisd(params.tilt_deg * to_rad, Vec3::UnitX()))
                         .toRotationMatrix();
  to_scan.translation() = params.offset_mm;
  // Each scan: its world (the design frame, or turned on its side) to its scan frame.
  const Eigen::Isometry3d upper_world_to_scan =
      params.upper_frame ? frameTransform(*params.upper_frame) : to_scan;
  const Eigen::Isometry3d lower_world_to_scan =
      params.lower_frame ? frameTransform(*params.lower_frame) : to_scan;
  pair.separate_frames =
      params.upper_frame || params.lower_frame || params.upper_lying || params.lower_lying;

  Rng scene_rng(mixSeed(params.seed, 0x5ce));
  const Scene upper_scene = buildScene(n, true, params, scene_rng);
  const Scene lower_scene = buildScene(next, false, params, scene_rng);
  const Eigen::Isometry3d upper_to_scan =
      params.upper_lying ? upper_world_to_scan * upper_scene.design_to_world : upper_world_to_scan;
  const Eigen::Isometry3d lower_to_scan =
      params.lower_lying ? lower_world_to_scan * lower_scene.design_to_world : lower_world_to_scan;
  const bool flip_upper = flipsNames(upper_to_scan);
  const bool flip_lower = flipsNames(lower_to_scan);
  pair.design_to_scan = upper_to_scan;

  pair.upper = generateScan(upper_scene, params, upper_world_to_scan,
                            upper_scene.design_to_world * Vec3(0, 0, -0.5 * params.height_mm), 11);
  pair.lower = generateScan(lower_scene, params, lower_world_to_scan,
                            lower_scene.design_to_world * Vec3(0, 0, 0.5 * params.height_mm), 12);
  pair.upper.face = faceTruth(n, FaceSide::Upper, upper_to_scan, flip_upper);
  pair.lower.face = faceTruth(next, FaceSide::Lower, lower_to_scan, flip_lower);
  pair.upper.face.warp_mm = params.upper_face_warp_mm;
  pair.lower.face.warp_mm = params.lower_face_warp_mm;
  pair.upper.design_to_scan = upper_to_scan;
  pair.lower.design_to_scan = lower_to_scan;
  pair.upper.lying = params.upper_lying;
  pair.lower.lying = params.lower_lying;

  const FaceFrame& frame = pair.upper.face.frame;
  pair.min_error_mm = 1e300;
  for (std::size_t c = 0; c < 4; ++c) {
    CornerErrorTruth& e = pair.errors[c];
    e.corner = kCornerNames[c];
    if (pair.separate_frames) {
      // The drawn stack, carried into N's scan frame.
      const std::size_t k = flip_upper ? (c + 2) % 4 : c;
      e.delta_mm =
          upper_to_scan.linear() * (next.on(next.lower, next.quad[k]) - n.on(n.upper, n.quad[k]));
    } else {
      e.delta_mm = pair.lower.face.corners_mm[c] - pair.upper.face.corners_mm[c];
    }
    e.delta_plan_mm = Vec3(e.delta_mm.dot(frame.x_axis), e.delta_mm.dot(frame.y_axis),
                           e.delta_mm.dot(frame.z_axis));
    e.error_mm = e.delta_mm.norm();
    pair.max_error_mm = std::max(pair.max_error_mm, e.error_mm);
    pair.min_error_mm = std::min(pair.min_error_mm, e.error_mm);
  }
  pair.stack_twist_deg = stackTwistDeg(n, next);
  pair.seated = seatPair(n, next, params, upper_to_scan, lower_to_scan, flip_upper, flip_lower);

  for (const auto* scan : {&pair.upper, &pair.lower}) {
    const std::size_t on_face =
        scan->points_by_surface[static_cast<std::size_t>(SynthSurface::EndFace)];
    if (on_face < 2000) {
      pair.warnings.push_back(std::string(scan == &pair.upper ? "upper" : "lower") +
                              " scan: only " + std::to_string(on_face) +
                              " points on its end faces; raise points for a usable face");
    }
  }
  pair.elapsed_ms = watch.elapsedMs();
  return pair;
}

std::vector<PtxStation> ptxStations(const SynthScan& scan) {
  const Cloud& cloud = scan.cloud;
  if (cloud.station.size() != cloud.size()) {
    throw Error(kStage, "the scan has no station index per point", ErrorKind::InvalidInput);
  }
  std::vector<PtxStation> out(scan.stations.size());
  for (std::size_t s = 0; s < out.size(); ++s) {
    out[s].station_to_common.linear() = scan.stations[s].rotation;
    out[s].station_to_common.translation() = scan.stations[s].position_mm;
    out[s].cloud.points.reserve(scan.stations[s].points);
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::size_t s = cloud.station[i];
    if (s >= out.size()) throw Error(kStage, "station index out of range", ErrorKind::InvalidInput);
    const SynthStation& st = scan.stations[s];
    out[s].cloud.points.push_back(
        (st.rotation.transpose() * (cloud.world(i) - st.position_mm)).cast<float>());
  }
  return out;
}

}  // namespace towerscan::engine
