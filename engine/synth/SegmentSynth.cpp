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
// Sampling: every surface is cut into tiles; a tile receives from each station that sees
// it points in proportion to area / r² (uniform angular scanning). Counts are drawn
// sequentially; the points themselves are drawn in fixed chunks, each with its own RNG
// seeded from (seed, scan, chunk), so the result does not depend on the thread count.

#include "engine/synth/SegmentSynth.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

namespace towerscan::engine {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

constexpr const char* kStage = "synth";
constexpr double kPi = 3.14159265358979323846;
/// Points per generation chunk: the unit of parallel work and of RNG seeding.
constexpr std::size_t kChunkPoints = std::size_t{1} << 16;
/// Stations closer than this do not get a denser patch (avoids 1/r² blowing up), mm.
constexpr double kMinRangeMm = 1000.0;
/// Uniform angular scanning puts cos(incidence) / r² points per unit area; the floor keeps
/// grazing views (a lower end face seen from below) from vanishing, as rough steel still
/// returns there and the paper fills such areas with a handheld scanner.
constexpr double kMinIncidence = 0.2;
constexpr double kSegmentTileMm = 250.0;
constexpr double kSceneTileMm = 600.0;
/// Visibility of a tile is estimated from this many sample points.
constexpr int kVisibilitySamples = 5;

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return splitmix(splitmix(splitmix(seed) ^ a) ^ b);
}

/// mt19937_64 (its output is fixed by the standard) with our own distributions, so
/// the scans do not depend on the standard library's distribution code.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  /// [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal by Box–Muller.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double radius = std::sqrt(-2.0 * std::log(1.0 - uniform()));
    const double angle = 2.0 * kPi * uniform();
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}
Vec2 leftNormal(const Vec2& d) {
  return {-d.y(), d.x()};
}

/// Intersection of the lines p + s·d and q + t·e (not parallel).
Vec2 intersectLines(const Vec2& p, const Vec2& d, const Vec2& q, const Vec2& e) {
  return p + d * (cross2(q - p, e) / cross2(d, e));
}

/// Inside or on a counter-clockwise convex polygon.
bool insideConvex(const std::vector<Vec2>& polygon, const Vec2& q) {
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    if (cross2(polygon[(i + 1) % n] - polygon[i], q - polygon[i]) < 0.0) return false;
  }
  return true;
}

/// z = z0 + gx·x + gy·y in the design frame.
struct EndPlane {
  double z0 = 0.0;
  double gx = 0.0;
  double gy = 0.0;
  [[nodiscard]] double at(double x, double y) const { return z0 + gx * x + gy * y; }
  [[nodiscard]] double above(const Vec3& p) const { return p.z() - at(p.x(), p.y()); }
  [[nodiscard]] Vec3 upNormal() const { return Vec3(-gx, -gy, 1.0).normalized(); }
};

using PlanQuad = std::array<Vec2, 4>;

/// A plan segment a → b of an inner surface; the cell it faces is on its left.
struct InnerFace {
  Vec2 a;
  Vec2 b;
  int cell = 0;
};

/// The plan section at design z = 0: everything counter-clockwise.
struct Section {
  std::vector<Vec2> outer;
  std::vector<Vec2> inner;
  std::array<std::size_t, 4> side_edge{};  ///< edge index of the side from corner k to k+1
  std::vector<PlanQuad> steel;             ///< end-face steel: ring, chamber walls, rib ends
  std::vector<Vec2> wall_points;           ///< chamber wall centre lines: point,
  std::vector<Vec2> wall_normals;          ///< and the normal towards the next cell
  std::vector<InnerFace> inner_faces;

  [[nodiscard]] int cellOf(const Vec2& q) const {
    int cell = 0;
    for (std::size_t j = 0; j < wall_points.size(); ++j) {
      if (wall_normals[j].dot(q - wall_points[j]) > 0.0) ++cell;
    }
    return cell;
  }
};

/// One segment: a prism of `quad` along (lean, 1), between two end planes.
struct Segment {
  std::array<Vec2, 4> quad{};  ///< section corners at z = 0, by nominal CornerName
  Vec2 lean = Vec2::Zero();
  EndPlane lower;
  EndPlane upper;
  Section section;

  [[nodiscard]] Vec3 axis() const { return {lean.x(), lean.y(), 1.0}; }
  [[nodiscard]] Vec3 on(const EndPlane& e, const Vec2& q) const {
    const double h = e.at(q.x(), q.y()) / (1.0 - e.gx * lean.x() - e.gy * lean.y());
    return {q.x() + h * lean.x(), q.y() + h * lean.y(), h};
  }
  [[nodiscard]] Vec2 planOf(const Vec3& p) const {
    return {p.x() - p.z() * lean.x(), p.y() - p.z() * lean.y()};
  }
};

std::array<Vec2, 4> nominalQuad(const SynthParams& p) {
  const double hx = 0.5 * p.length_mm;
  const double hy = 0.5 * p.width_mm;
  return {Vec2(-hx, -hy), Vec2(hx, -hy), Vec2(hx, hy), Vec2(-hx, hy)};
}

/// Parameter intervals [t0, t1] along an edge that are not free inner surface.
using Cuts = std::vector<std::pair<double, double>>;

Section buildSection(const std::array<Vec2, 4>& quad, const SynthParams& p) {
  Section s;
  const double chamfer = p.chamfer_mm;
  for (std::size_t k = 0; k < 4; ++k) {
    if (chamfer > 0.0) {
      const Vec2& q = quad[k];
      s.outer.push_back(q + chamfer * (quad[(k + 3) % 4] - q).normalized());
      s.outer.push_back(q + chamfer * (quad[(k + 1) % 4] - q).normalized());
      s.side_edge[k] = 2 * k + 1;
    } else {
      s.outer.push_back(quad[k]);
      s.side_edge[k] = k;
    }
  }
  const std::size_t n = s.outer.size();
  std::vector<Vec2> dirs(n);
  std::vector<Vec2> bases(n);
  for (std::size_t i = 0; i < n; ++i) {
    dirs[i] = (s.outer[(i + 1) % n] - s.outer[i]).normalized();
    bases[i] = s.outer[i] + p.plate_mm * leftNormal(dirs[i]);
  }
  s.inner.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t prev = (i + n - 1) % n;
    s.inner[i] = intersectLines(bases[prev], dirs[prev], bases[i], dirs[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    s.steel.push_back({s.outer[i], s.outer[(i + 1) % n], s.inner[(i + 1) % n], s.inner[i]});
  }

  auto edgeParam = [&s, n](std::size_t edge, const Vec2& q) {
    return (q - s.inner[edge]).dot((s.inner[(edge + 1) % n] - s.inner[edge]).normalized());
  };
  std::vector<Cuts> cuts(n);
  const std::size_t bottom = s.side_edge[0];
  const std::size_t top = s.side_edge[2];
  const Vec2 bottom_dir = s.inner[(bottom + 1) % n] - s.inner[bottom];
  const Vec2 top_dir = s.inner[(top + 1) % n] - s.inner[top];
  for (int j = 1; j < p.cells; ++j) {
    const double f = static_cast<double>(j) / p.cells;
    const Vec2 b = quad[0] + f * (quad[1] - quad[0]);
    const Vec2 t = quad[3] + f * (quad[2] - quad[3]);
    const Vec2 d = (t - b).normalized();
    const Vec2 normal(d.y(), -d.x());  // towards the next cell (+x)
    const Vec2 left = b - 0.5 * p.chamber_wall_mm * normal;
    const Vec2 right = b + 0.5 * p.chamber_wall_mm * normal;
    const Vec2 bl = intersectLines(left, d, s.inner[bottom], bottom_dir);
    const Vec2 br = intersectLines(right, d, s.inner[bottom], bottom_dir);
    const Vec2 tr = intersectLines(right, d, s.inner[top], top_dir);
    const Vec2 tl = intersectLines(left, d, s.inner[top], top_dir);
    s.steel.push_back({bl, br, tr, tl});
    s.wall_points.push_back(b);
    s.wall_normals.push_back(normal);
    cuts[bottom].emplace_back(edgeParam(bottom, bl), edgeParam(bottom, br));
    cuts[top].emplace_back(edgeParam(top, tr), edgeParam(top, tl));
    s.inner_faces.push_back({bl, tl, j - 1});
    s.inner_faces.push_back({tr, br, j});
  }

  if (p.rib_depth_mm > 0.0) {
    for (std::size_t k = 0; k < 4; ++k) {
      const std::size_t e = s.side_edge[k];
      const Vec2 a = s.inner[e];
      const Vec2 u = (s.inner[(e + 1) % n] - a).normalized();
      const Vec2 inward = leftNormal(u);
      const double length = (s.inner[(e + 1) % n] - a).norm();
      const double margin = p.rib_depth_mm + 150.0;
      if (length <= 2.0 * margin) continue;
      const auto count =
          static_cast<int>(std::floor((length - 2.0 * margin) / p.rib_spacing_mm)) + 1;
      const double first = 0.5 * (length - (count - 1) * p.rib_spacing_mm);
      const Cuts walls = cuts[e];
      for (int r = 0; r < count; ++r) {
        const double at = first + r * p.rib_spacing_mm;
        const double t0 = at - 0.5 * p.rib_thickness_mm;
        const double t1 = at + 0.5 * p.rib_thickness_mm;
        const bool near_wall = std::any_of(walls.begin(), walls.end(), [&](const auto& w) {
          return t1 > std::min(w.first, w.second) - 150.0 &&
                 t0 < std::max(w.first, w.second) + 150.0;
        });
        if (near_wall) continue;
        const Vec2 b0 = a + t0 * u;
        const Vec2 b1 = a + t1 * u;
        const Vec2 d = p.rib_depth_mm * inward;
        s.steel.push_back({b0, b1, b1 + d, b0 + d});
        cuts[e].emplace_back(t0, t1);
        const int cell = s.cellOf(0.5 * (b0 + b1) + 0.5 * d);
        s.inner_faces.push_back({b0, b0 + d, cell});
        s.inner_faces.push_back({b1 + d, b1, cell});
        s.inner_faces.push_back({b0 + d, b1 + d, cell});
      }
    }
  }

  // The inner sides of the outer plates, between the walls and ribs standing on them.
  for (std::size_t e = 0; e < n; ++e) {
    auto& c = cuts[e];
    for (auto& interval : c) {
      if (interval.first > interval.second) std::swap(interval.first, interval.second);
    }
    std::sort(c.begin(), c.end());
    const Vec2 a = s.inner[e];
    const Vec2 ab = s.inner[(e + 1) % n] - a;
    const double length = ab.norm();
    const Vec2 u = ab / length;
    double from = 0.0;
    auto piece = [&](double t0, double t1) {
      if (t1 - t0 < 1.0) return;
      const Vec2 pa = a + t0 * u;
      const Vec2 pb = a + t1 * u;
      s.inner_faces.push_back({pa, pb, s.cellOf(0.5 * (pa + pb) + leftNormal(u))});
    };
    for (const auto& interval : c) {
      piece(from, interval.first);
      from = std::max(from, interval.second);
    }
    piece(from, length);
  }
  return s;
}

struct Box {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
};

/// Does the open segment p → s pass through `box` grown by `grow`?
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

/// A planar convex quad of one kind of surface, in the design frame.
struct Patch {
  std::array<Vec3, 4> v{};
  Vec3 normal = Vec3::UnitZ();  ///< the side that can be seen
  SynthSurface kind = SynthSurface::OuterWall;
  std::uint32_t occluders = 0;  ///< bit i: occluder i may hide it
  int cell = -1;                ///< inner surfaces: seen only through this cell's open end
  bool contact = false;         ///< hidden where it rests on a support
  double tile_mm = kSegmentTileMm;
  double density = 1.0;  ///< multiplier of the points it receives
};

struct Scene {
  Segment segment;
  std::vector<Patch> patches;
  std::vector<Box> occluders;   ///< 0: the segment's body, then supports, then clutter
  std::vector<Box> footprints;  ///< support footprints (x, y)
  std::vector<Vec3> stations;   ///< design frame
  std::vector<double> headings_rad;
  /// Per station: the registration error applied to its points (identity when none).
  std::vector<Eigen::Isometry3d> misregistration;
  std::vector<bool> elevated;  ///< per station
  Box outlier_box;
};

/// Does station `s` see point `p` of `patch`? `candidates` are the occluders worth testing.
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

/// A sub-quad of a patch, split into two triangles for uniform sampling.
struct Tile {
  Vec3 v0 = Vec3::Zero();
  Vec3 e1 = Vec3::Zero();
  Vec3 e2 = Vec3::Zero();
  Vec3 e3 = Vec3::Zero();
  double first_share = 1.0;  ///< area share of triangle (v0, v1, v2)
  double area = 0.0;
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;
  std::uint32_t patch = 0;

  [[nodiscard]] Vec3 sample(Rng& rng) const {
    double a = rng.uniform();
    double b = rng.uniform();
    if (a + b > 1.0) {
      a = 1.0 - a;
      b = 1.0 - b;
    }
    return rng.uniform() < first_share ? Vec3(v0 + a * e1 + b * e2) : Vec3(v0 + a * e2 + b * e3);
  }
};

std::vector<Tile> tilePatches(const std::vector<Patch>& patches) {
  std::vector<Tile> tiles;
  for (std::size_t index = 0; index < patches.size(); ++index) {
    const Patch& patch = patches[index];
    const auto& v = patch.v;
    const double along = std::max((v[1] - v[0]).norm(), (v[2] - v[3]).norm());
    const double across = std::max((v[3] - v[0]).norm(), (v[2] - v[1]).norm());
    const int n = std::max(1, static_cast<int>(std::ceil(along / patch.tile_mm)));
    const int m = std::max(1, static_cast<int>(std::ceil(across / patch.tile_mm)));
    auto grid = [&v](double a, double b) {
      return Vec3((1 - a) * (1 - b) * v[0] + a * (1 - b) * v[1] + a * b * v[2] +
                  (1 - a) * b * v[3]);
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) {
        const double a0 = static_cast<double>(i) / n;
        const double a1 = static_cast<double>(i + 1) / n;
        const double b0 = static_cast<double>(j) / m;
        const double b1 = static_cast<double>(j + 1) / m;
        const Vec3 q0 = grid(a0, b0);
        const Vec3 q1 = grid(a1, b0);
        const Vec3 q2 = grid(a1, b1);
        const Vec3 q3 = grid(a0, b1);
        Tile t;
        t.v0 = q0;
        t.e1 = q1 - q0;
        t.e2 = q2 - q0;
        t.e3 = q3 - q0;
        const double first = 0.5 * t.e1.cross(t.e2).norm();
        const double second = 0.5 * t.e2.cross(t.e3).norm();
        t.area = first + second;
        if (t.area <= 0.0) continue;
        t.first_share = first / t.area;
        t.centre = 0.25 * (q0 + q1 + q2 + q3);
        t.radius = std::max({(q0 - t.centre).norm(), (q1 - t.centre).norm(), (q2 - t.centre).norm(),
                             (q3 - t.centre).norm()});
        t.patch = static_cast<std::uint32_t>(index);
        tiles.push_back(t);
      }
    }
  }
  return tiles;
}

/// Points one station puts on one tile.
struct Job {
  std::uint32_t tile = 0;
  std::uint16_t station = 0;
  bool test_each = false;  ///< partly hidden: test every point's line of sight
  std::uint32_t candidates = 0;
  std::size_t count = 0;
};

struct Chunk {
  std::size_t first_job = 0;
  std::size_t end_job = 0;
  std::size_t start = 0;  ///< first output slot
  std::size_t count = 0;  ///< points drawn (some may be rejected as hidden)
  bool outliers = false;
};

/// Moves `count` elements from `from` down to `to` (to <= from; the ranges may overlap).
template <typename T>
void moveDown(std::vector<T>& v, std::size_t from, std::size_t count, std::size_t to) {
  const auto first = v.begin() + static_cast<std::ptrdiff_t>(from);
  std::copy(first, first + static_cast<std::ptrdiff_t>(count),
            v.begin() + static_cast<std::ptrdiff_t>(to));
}

SynthScan generateScan(const Scene& scene, const SynthParams& p, const Eigen::Isometry3d& to_scan,
                       const Vec3& origin_design, std::uint64_t salt) {
  const std::vector<Tile> tiles = tilePatches(scene.patches);
  const std::size_t stations = scene.stations.size();

  // Visibility of every (tile, station): the share of sample points seen, and the
  // occluders that might cut through the tile's view.
  std::vector<double> seen(tiles.size() * stations, 0.0);
  std::vector<std::uint32_t> candidates(tiles.size() * stations, 0);
  const auto tile_count = static_cast<std::int64_t>(tiles.size());
#pragma omp parallel for schedule(dynamic, 256) num_threads(p.threads)
  for (std::int64_t ti = 0; ti < tile_count; ++ti) {
    const auto i = static_cast<std::size_t>(ti);
    const Tile& t = tiles[i];
    const Patch& patch = scene.patches[t.patch];
    const std::array<Vec3, kVisibilitySamples> samples = {
        t.centre, t.centre + 0.9 * (t.v0 - t.centre), t.centre + 0.9 * (t.v0 + t.e1 - t.centre),
        t.centre + 0.9 * (t.v0 + t.e2 - t.centre), t.centre + 0.9 * (t.v0 + t.e3 - t.centre)};
    for (std::size_t s = 0; s < stations; ++s) {
      const Vec3& st = scene.stations[s];
      std::uint32_t bits = 0;
      for (std::uint32_t mask = patch.occluders; mask != 0; mask &= mask - 1) {
        const int o = std::countr_zero(mask);
        if (segmentHitsBox(t.centre, st, scene.occluders[static_cast<std::size_t>(o)],
                           t.radius + 1.0)) {
          bits |= 1U << o;
        }
      }
      int visible = 0;
      for (const auto& q : samples) visible += sees(scene, patch, q, st, bits) ? 1 : 0;
      seen[i * stations + s] = static_cast<double>(visible) / kVisibilitySamples;
      candidates[i * stations + s] = bits;
    }
  }

  const auto total = static_cast<double>(p.points);
  const auto outliers = static_cast<std::size_t>(std::llround(p.outlier_fraction * total));
  double expected = 0.0;
  std::vector<double> weight(tiles.size() * stations, 0.0);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    for (std::size_t s = 0; s < stations; ++s) {
      const Vec3 view = scene.stations[s] - tiles[i].centre;
      const double r = std::max(view.norm(), kMinRangeMm);
      const double incidence =
          std::max(scene.patches[tiles[i].patch].normal.dot(view) / view.norm(), kMinIncidence);
      weight[i * stations + s] =
          scene.patches[tiles[i].patch].density * tiles[i].area * incidence / (r * r);
      expected += weight[i * stations + s] * seen[i * stations + s];
    }
  }
  if (expected <= 0.0) throw Error(kStage, "no station sees the scene", ErrorKind::Internal);
  const double scale = (total - static_cast<double>(outliers)) / expected;

  Rng count_rng(mixSeed(p.seed, salt, 1));
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const Patch& patch = scene.patches[tiles[i].patch];
    for (std::size_t s = 0; s < stations; ++s) {
      const std::size_t k = i * stations + s;
      if (seen[k] <= 0.0) continue;
      const double lambda = weight[k] * scale;
      double whole = std::floor(lambda);
      if (count_rng.uniform() < lambda - whole) whole += 1.0;
      if (whole <= 0.0) continue;
      Job job;
      job.tile = static_cast<std::uint32_t>(i);
      job.station = static_cast<std::uint16_t>(s);
      job.candidates = candidates[k];
      job.test_each = seen[k] < 1.0 || job.candidates != 0 || patch.cell >= 0 || patch.contact;
      job.count = static_cast<std::size_t>(whole);
      jobs.push_back(job);
    }
  }

  std::vector<Chunk> chunks;
  std::size_t slots = 0;
  for (std::size_t j = 0; j < jobs.size();) {
    Chunk chunk;
    chunk.first_job = j;
    chunk.start = slots;
    while (j < jobs.size() && chunk.count < kChunkPoints) chunk.count += jobs[j++].count;
    chunk.end_job = j;
    slots += chunk.count;
    chunks.push_back(chunk);
  }
  for (std::size_t done = 0; done < outliers;) {
    Chunk chunk;
    chunk.outliers = true;
    chunk.start = slots;
    chunk.count = std::min(kChunkPoints, outliers - done);
    done += chunk.count;
    slots += chunk.count;
    chunks.push_back(chunk);
  }

  SynthScan scan;
  Cloud& cloud = scan.cloud;
  cloud.origin_mm = (to_scan * origin_design).array().round().matrix();
  cloud.points.resize(slots);
  cloud.station.resize(slots);
  if (p.labels) scan.labels.resize(slots);
  const Eigen::Matrix3d rotation = to_scan.linear();
  const Vec3 shift = to_scan.translation() - cloud.origin_mm;

  std::vector<std::size_t> kept(chunks.size(), 0);
  std::vector<std::size_t> by_surface(chunks.size() * kSynthSurfaceCount, 0);
  std::vector<std::size_t> by_station(chunks.size() * stations, 0);
  const auto chunk_count = static_cast<std::int64_t>(chunks.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(p.threads)
  for (std::int64_t ci = 0; ci < chunk_count; ++ci) {
    const auto c = static_cast<std::size_t>(ci);
    const Chunk& chunk = chunks[c];
    Rng rng(mixSeed(p.seed, salt, 2 + c));
    std::size_t out = chunk.start;
    auto emit = [&](const Vec3& design, std::size_t station, SynthSurface kind) {
      cloud.points[out] = (rotation * design + shift).cast<float>();
      cloud.station[out] = static_cast<std::uint16_t>(station);
      if (p.labels) scan.labels[out] = kind;
      ++by_surface[c * kSynthSurfaceCount + static_cast<std::size_t>(kind)];
      ++by_station[c * stations + station];
      ++out;
    };
    if (chunk.outliers) {
      const Box& b = scene.outlier_box;
      for (std::size_t k = 0; k < chunk.count; ++k) {
        const Vec3 q(rng.uniform(b.lo.x(), b.hi.x()), rng.uniform(b.lo.y(), b.hi.y()),
                     rng.uniform(b.lo.z(), b.hi.z()));
        const auto station = std::min(
            stations - 1, static_cast<std::size_t>(rng.uniform() * static_cast<double>(stations)));
        emit(q, station, SynthSurface::Outlier);
      }
    } else {
      for (std::size_t j = chunk.first_job; j < chunk.end_job; ++j) {
        const Job& job = jobs[j];
        const Tile& tile = tiles[job.tile];
        const Patch& patch = scene.patches[tile.patch];
        const Vec3& st = scene.stations[job.station];
        for (std::size_t k = 0; k < job.count; ++k) {
          Vec3 q = tile.sample(rng);
          if (job.test_each && !sees(scene, patch, q, st, job.candidates)) continue;
          if (p.noise_mm > 0.0) q += (p.noise_mm * rng.normal()) * (q - st).normalized();
          if (p.registration_mm > 0.0) q = scene.misregistration[job.station] * q;
          emit(q, job.station, patch.kind);
        }
      }
    }
    kept[c] = out - chunk.start;
  }

  // Close the gaps left by hidden points, in chunk order.
  std::size_t write = 0;
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    const std::size_t from = chunks[c].start;
    if (from != write) {
      moveDown(cloud.points, from, kept[c], write);
      moveDown(cloud.station, from, kept[c], write);
      if (p.labels) moveDown(scan.labels, from, kept[c], write);
    }
    write += kept[c];
    for (std::size_t k = 0; k < kSynthSurfaceCount; ++k) {
      scan.points_by_surface[k] += by_surface[c * kSynthSurfaceCount + k];
    }
  }
  cloud.points.resize(write);
  cloud.station.resize(write);
  if (p.labels) scan.labels.resize(write);

  for (std::size_t s = 0; s < stations; ++s) {
    SynthStation station;
    station.position_mm = to_scan * scene.stations[s];
    station.rotation = rotation * Eigen::AngleAxisd(scene.headings_rad[s], Vec3::UnitZ()).matrix();
    station.elevated = scene.elevated[s];
    for (std::size_t c = 0; c < chunks.size(); ++c) station.points += by_station[c * stations + s];
    scan.stations.push_back(station);
  }
  return scan;
}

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
  return truth;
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
  n.section = buildSection(n.quad, params);
  next.section = buildSection(next.quad, params);

  const double to_rad = kPi / 180.0;
  Eigen::Isometry3d to_scan = Eigen::Isometry3d::Identity();
  to_scan.linear() = (Eigen::AngleAxisd(params.yaw_deg * to_rad, Vec3::UnitZ()) *
                      Eigen::AngleAxisd(params.tilt_deg * to_rad, Vec3::UnitX()))
                         .toRotationMatrix();
  to_scan.translation() = params.offset_mm;
  pair.design_to_scan = to_scan;

  // Name the corners so that the plan x axis points along +X of the scan (+Y on a tie).
  const Vec3 along = to_scan.linear() * Vec3::UnitX();
  const bool flip = along.x() < -1e-9 || (std::abs(along.x()) <= 1e-9 && along.y() < 0.0);

  Rng scene_rng(mixSeed(params.seed, 0x5ce));
  const Scene upper_scene = buildScene(n, true, params, scene_rng);
  const Scene lower_scene = buildScene(next, false, params, scene_rng);
  pair.upper = generateScan(upper_scene, params, to_scan, Vec3(0, 0, -0.5 * params.height_mm), 11);
  pair.lower = generateScan(lower_scene, params, to_scan, Vec3(0, 0, 0.5 * params.height_mm), 12);
  pair.upper.face = faceTruth(n, FaceSide::Upper, to_scan, flip);
  pair.lower.face = faceTruth(next, FaceSide::Lower, to_scan, flip);

  const FaceFrame& frame = pair.upper.face.frame;
  pair.min_error_mm = 1e300;
  for (std::size_t c = 0; c < 4; ++c) {
    CornerErrorTruth& e = pair.errors[c];
    e.corner = kCornerNames[c];
    e.delta_mm = pair.lower.face.corners_mm[c] - pair.upper.face.corners_mm[c];
    e.delta_plan_mm = Vec3(e.delta_mm.dot(frame.x_axis), e.delta_mm.dot(frame.y_axis),
                           e.delta_mm.dot(frame.z_axis));
    e.error_mm = e.delta_mm.norm();
    pair.max_error_mm = std::max(pair.max_error_mm, e.error_mm);
    pair.min_error_mm = std::min(pair.min_error_mm, e.error_mm);
  }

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
