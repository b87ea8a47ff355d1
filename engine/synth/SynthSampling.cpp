// Sampling one scan: every patch is cut into tiles; a tile receives from each station that
// sees it points in proportion to area / r² (uniform angular scanning). Counts are drawn
// sequentially; the points themselves are drawn in fixed chunks, each with its own RNG
// seeded from (seed, scan, chunk), so the result does not depend on the thread count.

#include "engine/synth/SynthInternal.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <bit>
#include <limits>

namespace towerscan::engine::synth {
namespace {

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

/// 0: the station model; 1: a dense end face; 2: a mixed-pixel rim band.
int budgetGroup(const Patch& patch) {
  return patch.rim ? 2 : patch.dense ? 1 : 0;
}

/// A patch as a target of the rays behind a rim: its plane and its edges.
struct RayTarget {
  std::array<Vec3, 4> v{};
  Vec3 normal = Vec3::UnitZ();
};

std::vector<RayTarget> rayTargets(const std::vector<Patch>& patches) {
  std::vector<RayTarget> out;
  for (const Patch& patch : patches) {
    if (patch.rim) continue;
    const Vec3 normal = (patch.v[1] - patch.v[0]).cross(patch.v[3] - patch.v[0]);
    if (normal.norm() <= 0.0) continue;
    out.push_back({patch.v, normal.normalized()});
  }
  return out;
}

/// Distance along `dir` from `from` to the first target further than 1 mm, or infinity.
double firstHit(const std::vector<RayTarget>& targets, const Vec3& from, const Vec3& dir) {
  double best = std::numeric_limits<double>::infinity();
  for (const RayTarget& t : targets) {
    const double along = t.normal.dot(dir);
    if (std::abs(along) < 1e-12) continue;
    const double at = t.normal.dot(t.v[0] - from) / along;
    if (!(at > 1.0 && at < best)) continue;
    const Vec3 x = from + at * dir;
    bool inside = true;
    double side = 0.0;
    for (std::size_t e = 0; e < 4 && inside; ++e) {
      const double turn = t.normal.dot((t.v[(e + 1) % 4] - t.v[e]).cross(x - t.v[e]));
      if (side == 0.0) side = turn;
      inside = turn * side >= 0.0;
    }
    if (inside) best = at;
  }
  return best;
}

/// A beam at q straddling the rim: its range becomes a random blend between the face and
/// whatever the beam meets just beyond the edge. False (q unchanged) when nothing is there.
bool mixPixel(const std::vector<RayTarget>& targets, const Patch& rim, const Vec3& station,
              Rng& rng, Vec3& q) {
  const double blend = rng.uniform();
  const Vec3 dir = (q - station).normalized();
  const Vec3 beyond = q + ((rim.rim_edge - q).dot(rim.rim_out) + 0.5) * rim.rim_out;
  const double at = firstHit(targets, beyond, dir);
  if (!std::isfinite(at)) return false;
  const double face_range = (q - station).norm();
  // Measured from just beyond the edge, a background right under the rim can come out a
  // little nearer than the face; a beam's blend never returns in front of its face.
  const double back_range = std::max(face_range, (beyond + at * dir - station).norm());
  q = station + (face_range + blend * (back_range - face_range)) * dir;
  return true;
}

/// Moves `count` elements from `from` down to `to` (to <= from; the ranges may overlap).
template <typename T>
void moveDown(std::vector<T>& v, std::size_t from, std::size_t count, std::size_t to) {
  const auto first = v.begin() + static_cast<std::ptrdiff_t>(from);
  std::copy(first, first + static_cast<std::ptrdiff_t>(count),
            v.begin() + static_cast<std::ptrdiff_t>(to));
}

}  // namespace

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
  // Dense faces (group 1) and their rims (group 2) get fixed budgets: spread over their tiles
  // by visible area, and over the stations seeing a tile by the station model's weights.
  std::vector<double> tile_visible(tiles.size(), 0.0);
  std::vector<double> tile_weight(tiles.size(), 0.0);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const int group = budgetGroup(scene.patches[tiles[i].patch]);
    for (std::size_t s = 0; s < stations; ++s) {
      const Vec3 view = scene.stations[s] - tiles[i].centre;
      const double r = std::max(view.norm(), kMinRangeMm);
      const double incidence =
          std::max(scene.patches[tiles[i].patch].normal.dot(view) / view.norm(), kMinIncidence);
      weight[i * stations + s] =
          scene.patches[tiles[i].patch].density * tiles[i].area * incidence / (r * r);
      if (group == 0) {
        expected += weight[i * stations + s] * seen[i * stations + s];
      } else {
        tile_visible[i] = std::max(tile_visible[i], seen[i * stations + s]);
        tile_weight[i] += weight[i * stations + s] * seen[i * stations + s];
      }
    }
  }
  std::array<double, 3> group_area{};
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const int group = budgetGroup(scene.patches[tiles[i].patch]);
    if (group > 0) group_area[static_cast<std::size_t>(group)] += tiles[i].area * tile_visible[i];
  }
  const double face_total = group_area[1] > 0.0 ? p.face_share * total : 0.0;
  std::array<double, 3> budget{};
  budget[2] = group_area[2] > 0.0 ? p.mixed_pixel_share * face_total : 0.0;
  budget[1] = face_total - budget[2];
  if (expected <= 0.0) throw Error(kStage, "no station sees the scene", ErrorKind::Internal);
  const double scale = (total - static_cast<double>(outliers) - budget[1] - budget[2]) / expected;

  Rng count_rng(mixSeed(p.seed, salt, 1));
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const Patch& patch = scene.patches[tiles[i].patch];
    for (std::size_t s = 0; s < stations; ++s) {
      const std::size_t k = i * stations + s;
      if (seen[k] <= 0.0) continue;
      const int group = budgetGroup(patch);
      const auto g = static_cast<std::size_t>(group);
      const double lambda = group == 0 ? weight[k] * scale
                                       : budget[g] * tiles[i].area * tile_visible[i] /
                                             group_area[g] * weight[k] / tile_weight[i];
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

  std::vector<RayTarget> targets;
  if (budget[2] > 0.0) targets = rayTargets(scene.patches);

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
          SynthSurface kind = patch.kind;
          if (patch.warp_mm != 0.0) {
            const Vec3 design = scene.lying ? Vec3(scene.world_to_design * q) : q;
            q += warpAt(scene.segment.planOf(design), patch.warp_mm, p) * patch.normal;
          }
          if (patch.rim && !mixPixel(targets, patch, st, rng, q)) kind = SynthSurface::EndFace;
          if (p.noise_mm > 0.0) q += (p.noise_mm * rng.normal()) * (q - st).normalized();
          if (p.registration_mm > 0.0) q = scene.misregistration[job.station] * q;
          emit(q, job.station, kind);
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

}  // namespace towerscan::engine::synth
