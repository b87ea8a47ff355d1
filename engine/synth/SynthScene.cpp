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

Scene buildScene(const Segment& g, bool upper_scan, const SynthParams& p, Rng& rng) {
  Scene scene;
  scene.segment = g;
  const Section& s = g.section;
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

  const bool high = upper_scan || p.both_faces;
  const bool low = !upper_scan || p.both_faces;
  if (high) scene.stations = placeStations(p, g.upper.z0 + p.station_rise_mm, -1e300, rng);
  scene.elevated.assign(scene.stations.size(), true);
  if (low) {
    // A tripod stands on the floor: at least 50 mm above it.
    for (const auto& st : placeStations(p, ground + p.low_station_height_mm, ground + 50.0, rng)) {
      scene.stations.push_back(st);
      scene.elevated.push_back(false);
    }
  }
  // Its own stream, so that turning the registration error on keeps the rest of the scene.
  Rng motion_rng(mixSeed(p.seed, 0x4e6, upper_scan ? 1 : 2));
  for (const auto& st : scene.stations) {
    scene.headings_rad.push_back(std::atan2(-st.y(), -st.x()));
    // A rigid error about the station: a shift of up to registration_mm and a turn that
    // moves a point 10 m away by up to as much again.
    const Vec3 shift =
        randomDirection(motion_rng) * motion_rng.uniform(0.5, 1.0) * p.registration_mm;
    const double angle = motion_rng.uniform(-1.0, 1.0) * p.registration_mm / 10000.0;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.translate(st + shift);
    motion.rotate(Eigen::AngleAxisd(angle, randomDirection(motion_rng)));
    motion.translate(-st);
    scene.misregistration.push_back(motion);
  }

  // Clutter: boxes, people and poles on the ground, clear of the segment and the stations.
  const double gx = 0.5 * p.length_mm + p.ground_margin_mm;
  const double gy = 0.5 * p.width_mm + p.ground_margin_mm;
  const std::array<Vec3, 4> sizes = {Vec3(1200, 1000, 900), Vec3(500, 350, 1750),
                                     Vec3(150, 150, 3000), Vec3(2000, 600, 2000)};
  for (int c = 0; c < p.clutter_objects; ++c) {
    const Vec3& size = sizes[static_cast<std::size_t>(c) % sizes.size()];
    for (int attempt = 0; attempt < 200; ++attempt) {
      const Vec2 centre(rng.uniform(-gx + 1000.0, gx - 1000.0),
                        rng.uniform(-gy + 1000.0, gy - 1000.0));
      const bool near_segment = std::abs(centre.x()) < 0.5 * p.length_mm + 1500.0 &&
                                std::abs(centre.y()) < 0.5 * p.width_mm + 1500.0;
      const bool near_station =
          std::any_of(scene.stations.begin(), scene.stations.end(),
                      [&](const Vec3& st) { return (st.head<2>() - centre).norm() < 1500.0; });
      if (near_segment || near_station) continue;
      scene.occluders.push_back(
          {Vec3(centre.x() - 0.5 * size.x(), centre.y() - 0.5 * size.y(), ground),
           Vec3(centre.x() + 0.5 * size.x(), centre.y() + 0.5 * size.y(), ground + size.z())});
      break;
    }
  }
  const auto all = static_cast<std::uint32_t>((std::uint64_t{1} << scene.occluders.size()) - 1);
  const std::uint32_t not_body = all & ~1U;

  // The segment: outer walls, both end faces, and the inside of the cells.
  Patch outer;
  outer.kind = SynthSurface::OuterWall;
  outer.occluders = not_body;
  for (std::size_t i = 0, n = s.outer.size(); i < n; ++i) {
    const Vec2 d = s.outer[(i + 1) % n] - s.outer[i];
    addWall(scene.patches, g, s.outer[i], s.outer[(i + 1) % n], Vec2(d.y(), -d.x()), outer);
  }
  Patch face;
  face.kind = SynthSurface::EndFace;
  face.occluders = not_body;
  for (const bool is_upper : {true, false}) {
    const EndPlane& plane = is_upper ? g.upper : g.lower;
    face.normal = is_upper ? plane.upNormal() : Vec3(-plane.upNormal());
    face.contact = !is_upper;
    face.density = !is_upper && low ? p.handheld_factor : 1.0;
    for (const auto& q : s.steel) {
      face.v = {g.on(plane, q[0]), g.on(plane, q[1]), g.on(plane, q[2]), g.on(plane, q[3])};
      scene.patches.push_back(face);
    }
  }
  Patch inner;
  inner.kind = SynthSurface::InnerWall;
  inner.occluders = not_body;
  for (const auto& f : s.inner_faces) {
    inner.cell = f.cell;
    addWall(scene.patches, g, f.a, f.b, leftNormal(f.b - f.a), inner);
  }

  // Supports, ground, the hall wall and the clutter.
  for (std::size_t i = 1; i < first_clutter; ++i) {
    Patch support;
    support.kind = SynthSurface::Support;
    support.occluders = all & ~(1U << i);
    support.tile_mm = kSegmentTileMm;
    addBox(scene.patches, scene.occluders[i], false, support);
  }
  Patch ground_patch;
  ground_patch.kind = SynthSurface::Ground;
  ground_patch.occluders = all;
  ground_patch.contact = true;
  ground_patch.tile_mm = kSceneTileMm;
  ground_patch.normal = Vec3::UnitZ();
  ground_patch.v = {Vec3(-gx, -gy, ground), Vec3(gx, -gy, ground), Vec3(gx, gy, ground),
                    Vec3(-gx, gy, ground)};
  scene.patches.push_back(ground_patch);
  Patch hall = ground_patch;
  hall.kind = SynthSurface::HallWall;
  hall.contact = false;
  hall.normal = -Vec3::UnitY();
  hall.v = {Vec3(gx, gy, ground), Vec3(-gx, gy, ground), Vec3(-gx, gy, ground + 5000.0),
            Vec3(gx, gy, ground + 5000.0)};
  scene.patches.push_back(hall);
  for (std::size_t i = first_clutter; i < scene.occluders.size(); ++i) {
    Patch clutter;
    clutter.kind = SynthSurface::Clutter;
    clutter.occluders = all & ~(1U << i);
    addBox(scene.patches, scene.occluders[i], true, clutter);
  }

  scene.outlier_box = {
      Vec3(-0.5 * p.length_mm - 2000.0, -0.5 * p.width_mm - 2000.0, ground),
      Vec3(0.5 * p.length_mm + 2000.0, 0.5 * p.width_mm + 2000.0, highest_face + 2000.0)};
  return scene;
}

}  // namespace towerscan::engine::synth
