#pragma once
// Internals of the scan generator (engine/synth/SegmentSynth.h), shared by its parts:
// the section geometry (SynthSection.cpp), the scene and visibility (SynthScene.cpp),
// the sampling (SynthSampling.cpp) and the truth (SegmentSynth.cpp). Not a public API.

#include "engine/synth/SegmentSynth.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace towerscan::engine::synth {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

inline constexpr const char* kStage = "synth";
inline constexpr double kPi = 3.14159265358979323846;
/// Points per generation chunk: the unit of parallel work and of RNG seeding.
inline constexpr std::size_t kChunkPoints = std::size_t{1} << 16;
/// Stations closer than this do not get a denser patch (avoids 1/r² blowing up), mm.
inline constexpr double kMinRangeMm = 1000.0;
/// Uniform angular scanning puts cos(incidence) / r² points per unit area; the floor keeps
/// grazing views (a lower end face seen from below) from vanishing, as rough steel still
/// returns there and the paper fills such areas with a handheld scanner.
inline constexpr double kMinIncidence = 0.2;
inline constexpr double kSegmentTileMm = 250.0;
inline constexpr double kSceneTileMm = 600.0;
/// Width of the band inside the rim of an end face's steel where a beam straddles the edge
/// and returns a mixed pixel, mm (a footprint of a few mm at 5-15 m).
inline constexpr double kRimBandMm = 2.0;
/// Visibility of a tile is estimated from this many sample points.
inline constexpr int kVisibilitySamples = 5;

inline std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

inline std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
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

inline double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}
inline Vec2 leftNormal(const Vec2& d) {
  return {-d.y(), d.x()};
}

/// Intersection of the lines p + s·d and q + t·e (not parallel).
inline Vec2 intersectLines(const Vec2& p, const Vec2& d, const Vec2& q, const Vec2& e) {
  return p + d * (cross2(q - p, e) / cross2(d, e));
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

inline std::array<Vec2, 4> nominalQuad(const SynthParams& p) {
  const double hx = 0.5 * p.length_mm;
  const double hy = 0.5 * p.width_mm;
  return {Vec2(-hx, -hy), Vec2(hx, -hy), Vec2(hx, hy), Vec2(-hx, hy)};
}

/// The plan section of a segment whose corners at z = 0 are `quad`.
Section buildSection(const std::array<Vec2, 4>& quad, const SynthParams& p);

struct Box {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
};

/// Does the open segment p → s pass through `box` grown by `grow`?
bool segmentHitsBox(const Vec3& p, const Vec3& s, const Box& box, double grow);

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
  /// A dense end face (SynthParams::face_share): its points come from a fixed budget.
  bool dense = false;
  /// Out-of-plane warp amplitude of an end face, mm (see warpAt).
  double warp_mm = 0.0;
  /// A mixed-pixel band on the steel side of a rim: the edge passes through rim_edge, and
  /// rim_out points out of the steel across it, in the face plane.
  bool rim = false;
  Vec3 rim_edge = Vec3::Zero();
  Vec3 rim_out = Vec3::Zero();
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
  /// A lying segment's scene is built in its world frame (SynthParams::upper_lying).
  bool lying = false;
  Eigen::Isometry3d design_to_world = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d world_to_design = Eigen::Isometry3d::Identity();
};

/// Does station `s` see point `p` of `patch`? `candidates` are the occluders worth testing.
bool sees(const Scene& scene, const Patch& patch, const Vec3& p, const Vec3& s,
          std::uint32_t candidates);

/// Does the line of sight p → s (design frame) leave `patch`'s cell through an open end?
bool leavesThroughCell(const Scene& scene, const Patch& patch, const Vec3& p, const Vec3& s);

/// The segment and its surroundings in the design frame: N's scan (`upper_scan`) or N+1's.
Scene buildScene(const Segment& g, bool upper_scan, const SynthParams& p, Rng& rng);

/// Samples one scan of `scene`, moved to the scan frame by `to_scan`; `salt` separates
/// the random streams of the two scans.
SynthScan generateScan(const Scene& scene, const SynthParams& p, const Eigen::Isometry3d& to_scan,
                       const Vec3& origin_design, std::uint64_t salt);

/// Out-of-plane warp at design plan point q of a face of amplitude A (SynthParams docs).
double warpAt(const Vec2& q, double amplitude_mm, const SynthParams& p);

/// The seated truth of N+1 on N from their exact geometry (SynthSeating.cpp). The
/// transforms take each segment's design frame to its scan; `flip_*` turn a scan's corner
/// names by 180° (SegmentSynth.cpp, faceTruth).
SeatedTruth seatPair(const Segment& n, const Segment& next, const SynthParams& p,
                     const Eigen::Isometry3d& upper_to_scan, const Eigen::Isometry3d& lower_to_scan,
                     bool flip_upper, bool flip_lower);

/// Turn of N+1's lower face against N's upper face as drawn, deg.
double stackTwistDeg(const Segment& n, const Segment& next);

}  // namespace towerscan::engine::synth
