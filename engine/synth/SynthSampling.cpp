// Sampling one scan: every patch is cut into tiles; a tile receives from each station that
// sees it points in proportion to area / r² (uniform angular scanning). Counts are drawn
// sequentially; the points themselves are drawn in fixed chunks, each with its own RNG
// seeded from (seed, scan, chunk), so the result does not depend on the thread count.

#include "engine/synth/SynthInternal.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <bit>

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

}  // namespace towerscan::engine::synth
