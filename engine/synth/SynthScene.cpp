// The scene around one segment: its patches (walls, end faces, inner surfaces), the
// supports, ground, hall wall and clutter, the stations, and the visibility test.

#include "engine/synth/SynthInternal.h"

#include <algorithm>
#include <bit>

namespace towerscan::engine::synth {
namespace {

void addWall(std::vector<Patch>& out, const Segment& g, const Vec2& a, const Vec2& b,
             const Vec2& facing, const Patch& prototype) {
  Patch patch = prototype;
  patch.v = {g.on(g.lower, a), g.on(g.lower, b), g.on(g.upper, b), g.on(g.upper, a)};
  Vec3 normal = (patch.v[1] - patch.v[0]).cross(g.axis()).normalized();
  if (normal.head<2>().dot(facing) < 0.0) normal = -normal;
  patch.normal = normal;
  out.push_back(patch);
}

void addBox(std::vector<Patch>& out, const Box& b, bool top, const Patch& prototype) {
  const Vec3& l = b.lo;
  const Vec3& h = b.hi;
  auto quad = [&](Vec3 v0, Vec3 v1, Vec3 v2, Vec3 v3, Vec3 normal) {
    Patch patch = prototype;
    patch.v = {v0, v1, v2, v3};
    patch.normal = normal;
    out.push_back(patch);
  };
  quad({l.x(), l.y(), l.z()}, {h.x(), l.y(), l.z()}, {h.x(), l.y(), h.z()}, {l.x(), l.y(), h.z()},
       -Vec3::UnitY());
  quad({h.x(), l.y(), l.z()}, {h.x(), h.y(), l.z()}, {h.x(), h.y(), h.z()}, {h.x(), l.y(), h.z()},
       Vec3::UnitX());
  quad({h.x(), h.y(), l.z()}, {l.x(), h.y(), l.z()}, {l.x(), h.y(), h.z()}, {h.x(), h.y(), h.z()},
       Vec3::UnitY());
  quad({l.x(), h.y(), l.z()}, {l.x(), l.y(), l.z()}, {l.x(), l.y(), h.z()}, {l.x(), h.y(), h.z()},
       -Vec3::UnitX());
  if (top) {
    quad({l.x(), l.y(), h.z()}, {h.x(), l.y(), h.z()}, {h.x(), h.y(), h.z()}, {l.x(), h.y(), h.z()},
         Vec3::UnitZ());
  }
}

Vec3 randomDirection(Rng& rng) {
  const double z = rng.uniform(-1.0, 1.0);
  const double angle = rng.uniform(0.0, 2.0 * kPi);
  const double r = std::sqrt(1.0 - z * z);
  return {r * std::cos(angle), r * std::sin(angle), z};
}

/// Stations evenly spaced along the segment's outline grown by the standoff (a rounded
/// rectangle), starting at the corner (−x, −y), with a little seeded jitter.
std::vector<Vec3> placeStations(const SynthParams& p, double z, double lowest_z, Rng& rng) {
  const double hx = 0.5 * p.length_mm;
  const double hy = 0.5 * p.width_mm;
  const double r = p.station_standoff_mm;
  const double arc = 0.5 * kPi * r;
  const std::array<double, 8> pieces = {arc, p.length_mm, arc, p.width_mm,
                                        arc, p.length_mm, arc, p.width_mm};
  double total = 0.0;
  for (double piece : pieces) total += piece;
  auto at = [&](double t) -> Vec2 {
    t = std::fmod(std::fmod(t, total) + total, total);
    const std::array<Vec2, 4> corners = {Vec2(-hx, -hy), Vec2(hx, -hy), Vec2(hx, hy),
                                         Vec2(-hx, hy)};
    for (std::size_t k = 0; k < 4; ++k) {
      // Corner arc k turns from the side before corner k to the side after it.
      const double start_angle = kPi + 0.5 * kPi * static_cast<double>(k);
      if (t <= pieces[2 * k]) {
        const double angle = start_angle + t / r;
        return corners[k] + r * Vec2(std::cos(angle), std::sin(angle));
      }
      t -= pieces[2 * k];
      const Vec2 side = (corners[(k + 1) % 4] - corners[k]).normalized();
      if (t <= pieces[2 * k + 1]) return corners[k] + r * Vec2(side.y(), -side.x()) + t * side;
      t -= pieces[2 * k + 1];
    }
    return corners[0];
  };
  std::vector<Vec3> out;
  for (int k = 0; k < p.stations; ++k) {
    const double t = 0.5 * arc + total * k / p.stations + rng.uniform(-300.0, 300.0);
    const Vec2 xy = at(t);
    out.emplace_back(xy.x(), xy.y(), std::max(lowest_z, z + rng.uniform(-200.0, 200.0)));
  }
  return out;
}

}  // namespace

bool segmentHitsBox(const Vec3& p, const Vec3& s, const Box& box, double grow) {
  const Vec3 d = s - p;
  double t0 = 1e-9;
  double t1 = 1.0 - 1e-9;
  for (int a = 0; a < 3; ++a) {
    const double lo = box.lo[a] - grow;
    const double hi = box.hi[a] + grow;
    if (std::abs(d[a]) < 1e-12) {
      if (p[a] < lo || p[a] > hi) return false;
      continue;
    }
    double ta = (lo - p[a]) / d[a];
    double tb = (hi - p[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

bool sees(const Scene& scene, const Patch& patch, const Vec3& p, const Vec3& s,
          std::uint32_t candidates) {
  if (patch.normal.dot(s - p) <= 0.0) return false;
  if (patch.contact) {
    for (const auto& f : scene.footprints) {
      if (p.x() >= f.lo.x() && p.x() <= f.hi.x() && p.y() >= f.lo.y() && p.y() <= f.hi.y()) {
        return false;
      }
    }
  }
  for (std::uint32_t bits = candidates; bits != 0; bits &= bits - 1) {
    const int i = std::countr_zero(bits);
    if (segmentHitsBox(p, s, scene.occluders[static_cast<std::size_t>(i)], 0.0)) return false;
  }
  if (patch.cell < 0) return true;
  // Inside a cell: the line of sight must leave through that cell's open end.
  if (scene.lying) {
    return leavesThroughCell(scene, patch, scene.world_to_design * p, scene.world_to_design * s);
  }
  return leavesThroughCell(scene, patch, p, s);
}

bool leavesThroughCell(const Scene& scene, const Patch& patch, const Vec3& p, const Vec3& s) {
  const Segment& g = scene.segment;
  double fp = g.upper.above(p);
  double fs = g.upper.above(s);
  if (!(fp < 0.0 && fs > 0.0)) {
    fp = g.lower.above(p);
    fs = g.lower.above(s);
    if (!(fp > 0.0 && fs < 0.0)) return false;
  }
  const Vec3 q = p + (fp / (fp - fs)) * (s - p);
  const Vec2 plan = g.planOf(q);
  return insideConvex(g.section.inner, plan) && g.section.cellOf(plan) == patch.cell;
}

namespace {

/// Per station: a rigid error about it, a shift of up to registration_mm and a turn that
/// moves a point 10 m away by up to as much again; and the heading towards the origin.
void addMisregistration(Scene& scene, const SynthParams& p, bool upper_scan) {
  // Its own stream, so that turning the registration error on keeps the rest of the scene.
  Rng motion_rng(mixSeed(p.seed, 0x4e6, upper_scan ? 1 : 2));
  for (const auto& st : scene.stations) {
    scene.headings_rad.push_back(std::atan2(-st.y(), -st.x()));
    const Vec3 shift =
        randomDirection(motion_rng) * motion_rng.uniform(0.5, 1.0) * p.registration_mm;
    const double angle = motion_rng.uniform(-1.0, 1.0) * p.registration_mm / 10000.0;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.translate(st + shift);
    motion.rotate(Eigen::AngleAxisd(angle, randomDirection(motion_rng)));
    motion.translate(-st);
    scene.misregistration.push_back(motion);
  }
}

/// Clutter: boxes, people and poles on the ground around `centre`, clear of the segment
/// (`half` its half extent in plan) and the stations; `reach` is the ground's half extent.
void addClutter(Scene& scene, const SynthParams& p, const Vec2& centre, const Vec2& half,
                const Vec2& reach, double ground, Rng& rng) {
  const std::array<Vec3, 4> sizes = {Vec3(1200, 1000, 900), Vec3(500, 350, 1750),
                                     Vec3(150, 150, 3000), Vec3(2000, 600, 2000)};
  for (int c = 0; c < p.clutter_objects; ++c) {
    const Vec3& size = sizes[static_cast<std::size_t>(c) % sizes.size()];
    for (int attempt = 0; attempt < 200; ++attempt) {
      const Vec2 at(centre.x() + rng.uniform(-reach.x() + 1000.0, reach.x() - 1000.0),
                    centre.y() + rng.uniform(-reach.y() + 1000.0, reach.y() - 1000.0));
      const bool near_segment = std::abs(at.x() - centre.x()) < half.x() + 1500.0 &&
                                std::abs(at.y() - centre.y()) < half.y() + 1500.0;
      const bool near_station =
          std::any_of(scene.stations.begin(), scene.stations.end(),
                      [&](const Vec3& st) { return (st.head<2>() - at).norm() < 1500.0; });
      if (near_segment || near_station) continue;
      scene.occluders.push_back(
          {Vec3(at.x() - 0.5 * size.x(), at.y() - 0.5 * size.y(), ground),
           Vec3(at.x() + 0.5 * size.x(), at.y() + 0.5 * size.y(), ground + size.z())});
      break;
    }
  }
}

/// Mixed-pixel patches along the rim of one end face's steel: a band kRimBandMm wide on
/// the steel side of every free edge (the outer outline and the inner surfaces' edges).
void addRimPatches(std::vector<Patch>& out, const Segment& g, const EndPlane& plane,
                   const Patch& face) {
  const Section& s = g.section;
  Patch rim = face;
  rim.kind = SynthSurface::MixedPixel;
  rim.rim = true;
  rim.dense = true;
  auto add = [&](const Vec2& a, const Vec2& b, const Vec2& into_steel) {
    const Vec2 band = kRimBandMm * into_steel;
    rim.v = {g.on(plane, a), g.on(plane, b), g.on(plane, b + band), g.on(plane, a + band)};
    rim.rim_edge = rim.v[0];
    rim.rim_out = (rim.v[0] - rim.v[3]).normalized();
    out.push_back(rim);
  };
  for (std::size_t i = 0, n = s.outer.size(); i < n; ++i) {
    const Vec2& a = s.outer[i];
    const Vec2& b = s.outer[(i + 1) % n];
    add(a, b, leftNormal((b - a).normalized()));
  }
  // Inner surfaces face the cell on their left: the steel is on the right.
  for (const auto& f : s.inner_faces) add(f.a, f.b, -leftNormal((f.b - f.a).normalized()));
}

/// Which end faces the scan looks at.
struct Views {
  bool high = false;  ///< the upper face
  bool low = false;   ///< the lower face
};

/// The segment's own patches (design frame): outer walls, both end faces, the inside of the
/// cells, and the rims of the dense faces. `standing`: the lower face rests on the supports.
void addSegmentPatches(std::vector<Patch>& out, const Segment& g, const SynthParams& p,
                       std::uint32_t not_body, const Views& views, bool upper_scan, bool standing) {
  const Section& s = g.section;
  Patch outer;
  outer.kind = SynthSurface::OuterWall;
  outer.occluders = not_body;
  for (std::size_t i = 0, n = s.outer.size(); i < n; ++i) {
    const Vec2 d = s.outer[(i + 1) % n] - s.outer[i];
    addWall(out, g, s.outer[i], s.outer[(i + 1) % n], Vec2(d.y(), -d.x()), outer);
  }
  Patch face;
  face.kind = SynthSurface::EndFace;
  face.occluders = not_body;
  std::vector<Patch> rims;
  for (const bool is_upper : {true, false}) {
    const EndPlane& plane = is_upper ? g.upper : g.lower;
    face.normal = is_upper ? plane.upNormal() : Vec3(-plane.upNormal());
    face.contact = standing && !is_upper;
    face.density = standing && !is_upper && views.low ? p.handheld_factor : 1.0;
    face.dense = p.face_share > 0.0 && (is_upper ? views.high : views.low);
    face.warp_mm =
        is_upper == upper_scan ? (upper_scan ? p.upper_face_warp_mm : p.lower_face_warp_mm) : 0.0;
    for (const auto& q : s.steel) {
      face.v = {g.on(plane, q[0]), g.on(plane, q[1]), g.on(plane, q[2]), g.on(plane, q[3])};
      out.push_back(face);
    }
    if (face.dense && p.mixed_pixel_share > 0.0) addRimPatches(rims, g, plane, face);
  }
  Patch inner;
  inner.kind = SynthSurface::InnerWall;
  inner.occluders = not_body;
  for (const auto& f : s.inner_faces) {
    inner.cell = f.cell;
    addWall(out, g, f.a, f.b, leftNormal(f.b - f.a), inner);
  }
  out.insert(out.end(), rims.begin(), rims.end());
}

/// Supports, ground, the hall wall at the ground's +y edge, and the clutter.
void addEnvironmentPatches(Scene& scene, std::size_t first_clutter, const Vec2& centre,
                           const Vec2& reach, double ground) {
  const auto all = static_cast<std::uint32_t>((std::uint64_t{1} << scene.occluders.size()) - 1);
  for (std::size_t i = 1; i < first_clutter; ++i) {
    Patch support;
    support.kind = SynthSurface::Support;
    support.occluders = all & ~(1U << i);
    support.tile_mm = kSegmentTileMm;
    addBox(scene.patches, scene.occluders[i], false, support);
  }
  const double x0 = centre.x() - reach.x();
  const double x1 = centre.x() + reach.x();
  const double y0 = centre.y() - reach.y();
  const double y1 = centre.y() + reach.y();
  Patch ground_patch;
  ground_patch.kind = SynthSurface::Ground;
  ground_patch.occluders = all;
  ground_patch.contact = true;
  ground_patch.tile_mm = kSceneTileMm;
  ground_patch.normal = Vec3::UnitZ();
  ground_patch.v = {Vec3(x0, y0, ground), Vec3(x1, y0, ground), Vec3(x1, y1, ground),
                    Vec3(x0, y1, ground)};
  scene.patches.push_back(ground_patch);
  Patch hall = ground_patch;
  hall.kind = SynthSurface::HallWall;
  hall.contact = false;
  hall.normal = -Vec3::UnitY();
  hall.v = {Vec3(x1, y1, ground), Vec3(x0, y1, ground), Vec3(x0, y1, ground + 5000.0),
            Vec3(x1, y1, ground + 5000.0)};
  scene.patches.push_back(hall);
  for (std::size_t i = first_clutter; i < scene.occluders.size(); ++i) {
    Patch clutter;
    clutter.kind = SynthSurface::Clutter;
    clutter.occluders = all & ~(1U << i);
    addBox(scene.patches, scene.occluders[i], true, clutter);
  }
}

/// A segment lying on its side (SynthParams::upper_lying / lower_lying), built in its world:
/// the design frame turned +90° about x, so the axis runs along −Y and design y is up.
Scene buildLyingScene(const Segment& g, bool upper_scan, const SynthParams& p, Rng& rng) {
  Scene scene;
  scene.segment = g;
  scene.lying = true;
  scene.design_to_world.linear() = Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitX()).toRotationMatrix();
  scene.world_to_design = scene.design_to_world.inverse();
  const Eigen::Isometry3d& to_world = scene.design_to_world;
  const Section& s = g.section;

  Box body{Vec3::Constant(1e300), Vec3::Constant(-1e300)};
  for (const auto& q : s.outer) {
    for (const auto& plane : {g.lower, g.upper}) {
      const Vec3 w = to_world * g.on(plane, q);
      body.lo = body.lo.cwiseMin(w);
      body.hi = body.hi.cwiseMax(w);
    }
  }
  scene.occluders.push_back(body);

  // The bottom side wall (design −y, the side from corner 0 to 1) rests on four supports
  // 200 mm in from its ends and from the chamfers.
  const std::size_t e = s.side_edge[0];
  const Vec2& a = s.outer[e];
  const Vec2& b = s.outer[(e + 1) % s.outer.size()];
  const Vec3 w0 = to_world * g.on(g.lower, a);
  const Vec3 normal =
      ((to_world * g.on(g.lower, b)) - w0).cross((to_world * g.on(g.upper, a)) - w0).normalized();
  auto wallZ = [&](double x, double y) {
    return w0.z() - (normal.x() * (x - w0.x()) + normal.y() * (y - w0.y())) / normal.z();
  };
  const double half = 0.5 * p.support_size_mm;
  const double sx = 0.5 * p.length_mm - p.chamfer_mm - 200.0 - half;
  std::vector<std::pair<Vec2, double>> tops;
  double lowest_top = 1e300;
  for (const double x : {-sx, sx}) {
    for (const double y : {body.lo.y() + 200.0 + half, body.hi.y() - 200.0 - half}) {
      double top = 1e300;
      for (const double dx : {-half, half}) {
        for (const double dy : {-half, half}) top = std::min(top, wallZ(x + dx, y + dy));
      }
      tops.emplace_back(Vec2(x, y), top - 0.5);
      lowest_top = std::min(lowest_top, top - 0.5);
    }
  }
  const double ground = lowest_top - p.support_height_mm;
  for (const auto& [centre, top] : tops) {
    const Box box{Vec3(centre.x() - half, centre.y() - half, ground),
                  Vec3(centre.x() + half, centre.y() + half, top)};
    scene.occluders.push_back(box);
    scene.footprints.push_back(box);
  }
  const std::size_t first_clutter = scene.occluders.size();

  // Tripods in a row in front of each end face the scan looks at, 1.6 m above the ground.
  Views views;
  views.high = upper_scan || p.both_faces;
  views.low = !upper_scan || p.both_faces;
  for (const bool is_upper : {true, false}) {
    if (!(is_upper ? views.high : views.low)) continue;
    const EndPlane& plane = is_upper ? g.upper : g.lower;
    const Vec3 centre = to_world * g.on(plane, Vec2::Zero());
    const Vec3 out = to_world.linear() * (is_upper ? plane.upNormal() : Vec3(-plane.upNormal()));
    const double span = p.length_mm + p.station_standoff_mm;
    for (int k = 0; k < p.stations; ++k) {
      const double x = -0.5 * span + span * (k + 0.5) / p.stations + rng.uniform(-300.0, 300.0);
      const double y = centre.y() + (out.y() > 0.0 ? 1.0 : -1.0) * p.station_standoff_mm +
                       rng.uniform(-200.0, 200.0);
      scene.stations.emplace_back(x, y, ground + 1600.0 + rng.uniform(-200.0, 200.0));
      scene.elevated.push_back(is_upper);
    }
  }
  addMisregistration(scene, p, upper_scan);

  const Vec2 centre = 0.5 * (body.lo + body.hi).head<2>();
  const Vec2 extent = 0.5 * (body.hi - body.lo).head<2>();
  const Vec2 reach = extent + Vec2::Constant(p.ground_margin_mm);
  addClutter(scene, p, centre, extent, reach, ground, rng);
  const auto all = static_cast<std::uint32_t>((std::uint64_t{1} << scene.occluders.size()) - 1);

  std::vector<Patch> own;
  addSegmentPatches(own, g, p, all & ~1U, views, upper_scan, false);
  for (Patch& patch : own) {
    for (auto& v : patch.v) v = to_world * v;
    patch.normal = to_world.linear() * patch.normal;
    patch.rim_edge = to_world * patch.rim_edge;
    patch.rim_out = to_world.linear() * patch.rim_out;
    // The bottom side wall is hidden where it rests on the supports.
    patch.contact =
        patch.contact || (patch.kind == SynthSurface::OuterWall && patch.normal.z() < -0.9);
    scene.patches.push_back(patch);
  }
  addEnvironmentPatches(scene, first_clutter, centre, reach, ground);
  scene.outlier_box = {Vec3(body.lo.x() - 2000.0, body.lo.y() - 2000.0, ground),
                       Vec3(body.hi.x() + 2000.0, body.hi.y() + 2000.0, body.hi.z() + 2000.0)};
  return scene;
}

}  // namespace

Scene buildScene(const Segment& g, bool upper_scan, const SynthParams& p, Rng& rng) {
  if (upper_scan ? p.upper_lying : p.lower_lying) return buildLyingScene(g, upper_scan, p, rng);
  Scene scene;
  scene.segment = g;
  const auto nominal = nominalQuad(p);

  double lowest_face = 1e300;
  double highest_face = -1e300;
  Vec2 lo = Vec2::Constant(1e300);
  Vec2 hi = Vec2::Constant(-1e300);
  for (const auto& q : g.quad) {
    lowest_face = std::min(lowest_face, g.on(g.lower, q).z());
    highest_face = std::max(highest_face, g.on(g.upper, q).z());
    for (const auto& plane : {g.lower, g.upper}) {
      const Vec2 xy = g.on(plane, q).head<2>();
      lo = lo.cwiseMin(xy);
      hi = hi.cwiseMax(xy);
    }
  }
  const double ground = lowest_face - p.support_height_mm;

  scene.occluders.push_back(
      {Vec3(lo.x(), lo.y(), lowest_face), Vec3(hi.x(), hi.y(), highest_face)});
  // Supports under the four corners, standing out 150 mm beyond the outer walls.
  for (const auto& corner : nominal) {
    const Vec2 sign(corner.x() > 0 ? 1.0 : -1.0, corner.y() > 0 ? 1.0 : -1.0);
    const Vec2 centre = corner - (0.5 * p.support_size_mm - 150.0) * sign;
    const Vec2 half = Vec2::Constant(0.5 * p.support_size_mm);
    double top = 1e300;
    for (const double dx : {-1.0, 1.0}) {
      for (const double dy : {-1.0, 1.0}) {
        top = std::min(top, g.lower.at(centre.x() + dx * half.x(), centre.y() + dy * half.y()));
      }
    }
    const Box box{Vec3(centre.x() - half.x(), centre.y() - half.y(), ground),
                  Vec3(centre.x() + half.x(), centre.y() + half.y(), top - 0.5)};
    scene.occluders.push_back(box);
    scene.footprints.push_back(box);
  }
  const std::size_t first_clutter = scene.occluders.size();

  Views views;
  views.high = upper_scan || p.both_faces;
  views.low = !upper_scan || p.both_faces;
  if (views.high) scene.stations = placeStations(p, g.upper.z0 + p.station_rise_mm, -1e300, rng);
  scene.elevated.assign(scene.stations.size(), true);
  if (views.low) {
    // A tripod stands on the floor: at least 50 mm above it.
    for (const auto& st : placeStations(p, ground + p.low_station_height_mm, ground + 50.0, rng)) {
      scene.stations.push_back(st);
      scene.elevated.push_back(false);
    }
  }
  addMisregistration(scene, p, upper_scan);

  const Vec2 half(0.5 * p.length_mm, 0.5 * p.width_mm);
  const Vec2 reach = half + Vec2::Constant(p.ground_margin_mm);
  addClutter(scene, p, Vec2::Zero(), half, reach, ground, rng);
  const auto all = static_cast<std::uint32_t>((std::uint64_t{1} << scene.occluders.size()) - 1);
  addSegmentPatches(scene.patches, g, p, all & ~1U, views, upper_scan, true);
  addEnvironmentPatches(scene, first_clutter, Vec2::Zero(), reach, ground);

  scene.outlier_box = {
      Vec3(-0.5 * p.length_mm - 2000.0, -0.5 * p.width_mm - 2000.0, ground),
      Vec3(0.5 * p.length_mm + 2000.0, 0.5 * p.width_mm + 2000.0, highest_face + 2000.0)};
  return scene;
}

}  // namespace towerscan::engine::synth
