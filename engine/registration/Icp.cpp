// Station refinement after the alpha-shape paper (Sec. 2.1): the stations are first put
// into one frame by their target-based transforms (eq. 1), then refined by point-to-plane
// ICP whose correspondences are validated by distance, normal angle and one-to-one
// uniqueness. The paper fuses local scans around targets; here whole stations are refined
// without targets, all at once: every overlapping pair gives correspondences and one
// linearised least-squares system over all non-anchor stations' motions is solved per
// iteration. Registered one at a time against the others, stations that all start wrong
// pull each other into a wrong minimum (docs/ACCURACY.md, "Multi-station").
#include "engine/registration/Icp.h"

#include "engine/core/Error.h"
#include "engine/core/Statistics.h"
#include "engine/core/Stopwatch.h"
#include "engine/preprocess/VoxelDownsample.h"
#include "engine/spatial/KdTree.h"
#include "engine/spatial/Parallel.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "registration";
// Each iteration narrows the correspondence distance by this factor.
constexpr double kShrink = 0.7;
// The point-to-plane bound narrows only once no station moves more than this share of it:
// the relative slide of stations that share mostly parallel planes is fixed by the few
// surfaces across them (clutter, poles), whose residuals a bound tightened early would
// reject, leaving the slide to creep by a fraction of a millimetre per iteration.
constexpr double kAnnealStep = 0.02;
// Once settled the stations follow a halved bound at once (0.7 took 3 more iterations).
constexpr double kAnnealShrink = 0.5;
constexpr std::size_t kWideStride = 4;
// Correspondences per block of the normal equations: blocks are summed in order, so the
// result does not depend on the thread count.
constexpr std::size_t kBlock = 4096;
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector12d = Eigen::Matrix<double, 12, 1>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;

double degrees(double radians) {
  return radians * 180.0 / std::numbers::pi;
}

double rotationDeg(const Eigen::Isometry3d& t) {
  return degrees(Eigen::AngleAxisd(t.linear()).angle());
}

// Downsampled points of one station in the centred frame, with normals (toward the station
// when its viewpoint is known) and a KD-tree over them.
struct Samples {
  std::vector<LocalPoint> points;
  std::vector<Eigen::Vector3f> normals;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  std::unique_ptr<KdTree> tree;
};

void validate(const IcpParams& p, std::size_t stations) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(p.leaf_mm)) throw Error(kStage, "leaf_mm must be positive");
  if (p.normal_neighbours < 3) throw Error(kStage, "normal_neighbours must be at least 3");
  if (!positive(p.min_distance_mm) || !positive(p.plane_distance_mm) ||
      p.min_distance_mm > p.max_distance_mm || p.plane_distance_mm > p.max_distance_mm) {
    throw Error(kStage, "need 0 < min_distance_mm, plane_distance_mm <= max_distance_mm");
  }
  if (!(p.max_normal_angle_deg > 0.0 && p.max_normal_angle_deg <= 90.0)) {
    throw Error(kStage, "max_normal_angle_deg must be in (0, 90]");
  }
  if (p.max_iterations < 1) throw Error(kStage, "max_iterations must be at least 1");
  if (!(p.min_constraint >= 0.0 && p.min_constraint < 1.0 && p.min_constraint_unoriented >= 0.0 &&
        p.min_constraint_unoriented < 1.0)) {
    throw Error(kStage, "min_constraint and min_constraint_unoriented must be in [0, 1)");
  }
  if (!positive(p.max_correction_mm) || !positive(p.max_correction_deg)) {
    throw Error(kStage, "the correction bounds must be positive");
  }
  if (!p.viewpoints_mm.empty() && p.viewpoints_mm.size() != stations) {
    throw Error(kStage, std::to_string(p.viewpoints_mm.size()) + " viewpoints for " +
                            std::to_string(stations) + " stations");
  }
  for (const auto& v : p.viewpoints_mm) {
    if (!v.allFinite()) throw Error(kStage, "a viewpoint is not finite");
  }
}

std::vector<Samples> sampleStations(const Cloud& cloud,
                                    const std::vector<std::vector<std::uint32_t>>& members,
                                    double leaf_mm, const Eigen::Vector3d& local_centre,
                                    const Eigen::Vector3d& centre, const IcpParams& params) {
  const std::size_t stations = members.size();
  std::vector<Samples> out(stations);
  const auto k = static_cast<std::size_t>(params.normal_neighbours);
  for (std::size_t s = 0; s < stations; ++s) {
    if (members[s].size() < k) continue;
    VoxelParams voxel;
    voxel.leaf_mm = leaf_mm;
    voxel.threads = params.threads;
    voxel.record_point_voxel = false;
    const Cloud sampled = voxelDownsample(selectPoints(cloud, members[s]), voxel).cloud;
    if (sampled.size() < k) continue;
    std::vector<LocalPoint> centred(sampled.size());
    const Eigen::Vector3f shift = local_centre.cast<float>();
    for (std::size_t i = 0; i < sampled.size(); ++i) centred[i] = sampled.points[i] - shift;
    const KdTree tree(centred);
    const bool oriented = !params.viewpoints_mm.empty();
    const Eigen::Vector3f eye =
        oriented ? Eigen::Vector3f((params.viewpoints_mm[s] - centre).cast<float>())
                 : Eigen::Vector3f::Zero();
    std::vector<Eigen::Vector3f> normals(centred.size(), Eigen::Vector3f::Zero());
    const auto n = static_cast<std::ptrdiff_t>(centred.size());
#pragma omp parallel num_threads(threadsFor(centred.size(), kParallelMinQueries, params.threads))
    {
      std::vector<std::uint32_t> idx(k);
      std::vector<float> d2(k);
#pragma omp for schedule(static)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        const LocalPoint& p = centred[static_cast<std::size_t>(i)];
        const std::size_t found = tree.knn(p, k, idx.data(), d2.data());
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t j = 0; j < found; ++j) mean += centred[idx[j]].cast<double>();
        mean /= static_cast<double>(found);
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < found; ++j) {
          const Eigen::Vector3d d = centred[idx[j]].cast<double>() - mean;
          cov += d * d.transpose();
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
        eig.computeDirect(cov);
        // Curved samples (poles, clutter) are kept: across stations that share mostly
        // parallel planes they are what fixes the slide along those planes.
        if (!(eig.eigenvalues().sum() > 0.0)) continue;
        Eigen::Vector3f normal = eig.eigenvectors().col(0).cast<float>();
        if (oriented && normal.dot(eye - p) < 0.0F) normal = -normal;
        normals[static_cast<std::size_t>(i)] = normal;
      }
    }
    Samples& samples = out[s];
    for (std::size_t i = 0; i < centred.size(); ++i) {
      if (normals[i].isZero()) continue;
      samples.points.push_back(centred[i]);
      samples.normals.push_back(normals[i]);
      samples.centroid += centred[i].cast<double>();
    }
    if (samples.points.size() < k) {
      samples = Samples{};
      continue;
    }
    samples.centroid /= static_cast<double>(samples.points.size());
    samples.tree = std::make_unique<KdTree>(samples.points);
  }
  return out;
}

// Median distance from a sample to its nearest neighbour in the same station, over every
// 16th sample of every station, mm.
double spacing(const std::vector<Samples>& samples) {
  std::vector<float> d;
  for (const auto& st : samples) {
    if (!st.tree) continue;
    for (std::size_t i = 0; i < st.points.size(); i += 16) {
      std::array<std::uint32_t, 2> idx{};
      std::array<float, 2> d2{};
      if (st.tree->knn(st.points[i], 2, idx.data(), d2.data()) == 2) d.push_back(std::sqrt(d2[1]));
    }
  }
  return median(std::move(d));
}

// One accepted correspondence of a source sample of station s with a target sample of t.
struct Match {
  std::uint32_t target = kNone;  ///< sample of t
  float sq_distance = 0.0F;
  float residual = 0.0F;  ///< point-to-plane, along t's normal, mm
};

// Current correspondences of every ordered station pair, matches[s][t][i] for sample i of s.
using PairMatches = std::vector<std::vector<std::vector<Match>>>;

struct MatchBounds {
  double distance_mm = 0.0;
  double cos_angle = 0.0;
  bool oriented = false;
  /// Only every stride-th sample of a station looks for correspondences.
  std::size_t stride = 1;
};

void findMatches(const std::vector<Samples>& samples, const std::vector<Eigen::Isometry3d>& pose,
                 const std::vector<bool>& usable, const MatchBounds& bounds, int threads,
                 PairMatches& matches) {
  const std::size_t stations = samples.size();
  const auto max_sq = static_cast<float>(bounds.distance_mm * bounds.distance_mm);
  for (std::size_t s = 0; s < stations; ++s) {
    for (std::size_t t = 0; t < stations; ++t) {
      std::vector<Match>& out = matches[s][t];
      out.assign(samples[s].points.size(), Match{});
      if (s == t || !usable[s] || !usable[t]) continue;
      // Sample i of s in t's sample frame, and t's normal in the scan frame.
      const Eigen::Isometry3f to_t = (pose[t].inverse() * pose[s]).cast<float>();
      const Eigen::Matrix3f rotate_t = pose[t].linear().cast<float>();
      const Eigen::Matrix3f rotate_s = pose[s].linear().cast<float>();
      const auto cos_angle = static_cast<float>(bounds.cos_angle);
      const Samples& a = samples[s];
      const Samples& b = samples[t];
      const auto n = static_cast<std::ptrdiff_t>(a.points.size());
#pragma omp parallel for num_threads(threadsFor(a.points.size(), kParallelMinQueries, threads)) \
    schedule(static)
      for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        if (i % bounds.stride != 0) continue;
        const LocalPoint q = to_t * a.points[i];
        std::uint32_t j = 0;
        float d2 = 0.0F;
        if (b.tree->knnWithin(q, 1, static_cast<float>(bounds.distance_mm), &j, &d2) == 0 ||
            d2 > max_sq) {
          continue;
        }
        const Eigen::Vector3f nt = rotate_t * b.normals[j];
        const float dot = (rotate_s * a.normals[i]).dot(nt);
        if ((bounds.oriented ? dot : std::abs(dot)) < cos_angle) continue;
        out[i] = {j, d2, (rotate_t * (q - b.points[j])).dot(nt)};
      }
    }
  }
}

// Drops, per ordered pair, the matches beyond the point-to-plane bound and all but the
// nearest source sample of each target sample.
void validateMatches(const std::vector<Samples>& samples, double plane_bound,
                     PairMatches& matches) {
  const std::size_t stations = samples.size();
  std::vector<std::uint32_t> best;
  for (std::size_t s = 0; s < stations; ++s) {
    for (std::size_t t = 0; t < stations; ++t) {
      std::vector<Match>& m = matches[s][t];
      if (s == t || m.empty()) continue;
      best.assign(samples[t].points.size(), kNone);
      for (std::size_t i = 0; i < m.size(); ++i) {
        if (m[i].target == kNone) continue;
        if (std::abs(m[i].residual) > plane_bound) {
          m[i].target = kNone;
          continue;
        }
        std::uint32_t& holder = best[m[i].target];
        if (holder == kNone) {
          holder = static_cast<std::uint32_t>(i);
        } else if (m[i].sq_distance < m[holder].sq_distance) {
          m[holder].target = kNone;
          holder = static_cast<std::uint32_t>(i);
        } else {
          m[i].target = kNone;
        }
      }
    }
  }
}

double medianAbsResidual(const PairMatches& matches) {
  std::vector<float> r;
  for (const auto& row : matches)
    for (const auto& pair : row)
      for (const auto& m : pair)
        if (m.target != kNone) r.push_back(std::abs(m.residual));
  return median(std::move(r));
}

struct StationFigures {
  std::size_t sources = 0;  ///< samples that looked for correspondences
  std::size_t correspondences = 0;
  std::size_t matched = 0;  ///< samples with a correspondence to any other station
  double sum_sq = 0.0;
};

std::vector<StationFigures> figures(const std::vector<Samples>& samples, const PairMatches& matches,
                                    std::size_t stride) {
  std::vector<StationFigures> out(samples.size());
  for (std::size_t s = 0; s < samples.size(); ++s) {
    for (std::size_t i = 0; i < samples[s].points.size(); i += stride) {
      ++out[s].sources;
      bool any = false;
      for (std::size_t t = 0; t < samples.size(); ++t) {
        const Match& m = matches[s][t][i];
        if (m.target == kNone) continue;
        any = true;
        ++out[s].correspondences;
        out[s].sum_sq += static_cast<double>(m.residual) * m.residual;
      }
      if (any) ++out[s].matched;
    }
  }
  return out;
}

// The joint Gauss-Newton step: the 6-DoF increments of all free stations (rotation about
// the centred frame's origin scaled by `radius` so all unknowns are in mm) minimising the
// Tukey-weighted point-to-plane residuals of every pair, solved only in the directions the
// system constrains: stations that share nothing but parallel planes cannot fix the slide
// along them, and a plain solve would move them there by noise. Returns one increment per
// station (zero for fixed ones), or nothing when nothing is constrained.
std::optional<std::vector<Vector6d>> jointStep(const std::vector<Samples>& samples,
                                               const std::vector<Eigen::Isometry3d>& pose,
                                               const std::vector<int>& unknown,
                                               const PairMatches& matches, double tukey,
                                               double radius, double min_constraint, int threads) {
  const std::size_t stations = samples.size();
  int free_count = 0;
  for (int u : unknown) free_count = std::max(free_count, u + 1);
  if (free_count == 0) return std::nullopt;
  const auto dim = static_cast<Eigen::Index>(6 * free_count);
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd atb = Eigen::VectorXd::Zero(dim);
  const double c2 = tukey * tukey;
  for (std::size_t s = 0; s < stations; ++s) {
    for (std::size_t t = 0; t < stations; ++t) {
      const std::vector<Match>& m = matches[s][t];
      if (s == t || m.empty() || (unknown[s] < 0 && unknown[t] < 0)) continue;
      const std::size_t blocks = (m.size() + kBlock - 1) / kBlock;
      std::vector<Matrix12d> block_ata(blocks, Matrix12d::Zero());
      std::vector<Vector12d> block_atb(blocks, Vector12d::Zero());
      const Samples& a = samples[s];
      const Samples& b = samples[t];
      const auto nb = static_cast<std::ptrdiff_t>(blocks);
#pragma omp parallel for num_threads(threadsFor(m.size(), kParallelMinQueries, threads)) \
    schedule(static)
      for (std::ptrdiff_t k = 0; k < nb; ++k) {
        const std::size_t begin = static_cast<std::size_t>(k) * kBlock;
        const std::size_t end = std::min(m.size(), begin + kBlock);
        Matrix12d& h = block_ata[static_cast<std::size_t>(k)];
        Vector12d& g = block_atb[static_cast<std::size_t>(k)];
        for (std::size_t i = begin; i < end; ++i) {
          if (m[i].target == kNone) continue;
          const double r = m[i].residual;
          const double u = 1.0 - r * r / c2;
          if (u <= 0.0) continue;
          const double w = u * u;
          const Eigen::Vector3d p = pose[s] * a.points[i].cast<double>();
          const Eigen::Vector3d q = pose[t] * b.points[m[i].target].cast<double>();
          const Eigen::Vector3d n = pose[t].linear() * b.normals[m[i].target].cast<double>();
          Vector12d row;
          row << p.cross(n) / radius, n, -q.cross(n) / radius, -n;
          h.selfadjointView<Eigen::Lower>().rankUpdate(row, w);
          g += row * (w * r);
        }
      }
      Matrix12d h = Matrix12d::Zero();
      Vector12d g = Vector12d::Zero();
      for (std::size_t k = 0; k < blocks; ++k) {
        h += block_ata[k];
        g += block_atb[k];
      }
      h = h.selfadjointView<Eigen::Lower>();
      const std::array<int, 2> idx{unknown[s], unknown[t]};
      for (int x = 0; x < 2; ++x) {
        if (idx[static_cast<std::size_t>(x)] < 0) continue;
        const Eigen::Index rx = 6 * idx[static_cast<std::size_t>(x)];
        atb.segment<6>(rx) += g.segment<6>(6 * x);
        for (int y = 0; y < 2; ++y) {
          if (idx[static_cast<std::size_t>(y)] < 0) continue;
          const Eigen::Index ry = 6 * idx[static_cast<std::size_t>(y)];
          ata.block<6, 6>(rx, ry) += h.block<6, 6>(6 * x, 6 * y);
        }
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ata);
  const double strongest = eig.eigenvalues().maxCoeff();
  if (!(strongest > 0.0)) return std::nullopt;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(dim);
  for (Eigen::Index k = 0; k < dim; ++k) {
    const double lambda = eig.eigenvalues()[k];
    if (lambda < min_constraint * strongest) continue;
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    x -= v * (v.dot(atb) / lambda);
  }
  if (!x.allFinite()) return std::nullopt;
  std::vector<Vector6d> steps(stations, Vector6d::Zero());
  for (std::size_t s = 0; s < stations; ++s) {
    if (unknown[s] >= 0) steps[s] = x.segment<6>(6 * unknown[s]);
  }
  return steps;
}

Eigen::Isometry3d increment(const Vector6d& x, double radius) {
  const Eigen::Vector3d w = x.head<3>() / radius;
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  if (w.norm() > 0.0)
    step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  step.translation() = x.tail<3>();
  return step;
}

struct StationState {
  bool diverged = false;
  std::string why;
  int iterations = 0;
};

// The stations' samples in a frame centred on the scan, and the scales of the solve.
struct Problem {
  std::size_t stations = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< of the centred frame, scan frame
  std::vector<Samples> samples;
  double radius = 1.0;  ///< rotations are scaled by it so all six unknowns are in mm
  double min_distance = 0.0;
  bool oriented = false;  ///< viewpoints known: normals face their station
};

Problem prepare(const Cloud& cloud, const IcpParams& params, std::size_t stations) {
  Problem pb;
  pb.stations = stations;
  // Centred coordinates keep the float samples and the linearised solve well scaled.
  Eigen::Vector3d local_centre = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) local_centre += p.cast<double>();
  local_centre /= static_cast<double>(cloud.size());
  pb.centre = cloud.origin_mm + local_centre;
  std::vector<std::vector<std::uint32_t>> members(stations);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    members[cloud.station[i]].push_back(static_cast<std::uint32_t>(i));
  }
  pb.oriented = !params.viewpoints_mm.empty();
  pb.samples = sampleStations(cloud, members, params.leaf_mm, local_centre, pb.centre, params);
  double radius_sq = 0.0;
  std::size_t total = 0;
  for (const auto& st : pb.samples) {
    for (const auto& p : st.points) radius_sq += p.cast<double>().squaredNorm();
    total += st.points.size();
  }
  // The samples' RMS radius.
  pb.radius =
      std::max(std::sqrt(radius_sq / static_cast<double>(std::max<std::size_t>(total, 1))), 1.0);
  // On a sparse scan the samples lie further apart than the leaf: a bound below twice their
  // spacing loses the true matches of every other sample and leaves the weak slides to noise.
  pb.min_distance =
      std::min(params.max_distance_mm, std::max(params.min_distance_mm, 2.0 * spacing(pb.samples)));
  return pb;
}

// Where the solve stands for each station.
struct Solve {
  std::vector<Eigen::Isometry3d> pose;
  std::vector<StationState> state;
  std::vector<StationFigures> last;
  std::vector<bool> converged;
  /// Why a station is left out of the later passes; empty while it takes part.
  std::vector<std::string> refused;

  explicit Solve(std::size_t stations)
      : pose(stations, Eigen::Isometry3d::Identity()),
        state(stations),
        last(stations),
        converged(stations, false),
        refused(stations) {}

  [[nodiscard]] bool takesPart(const Problem& pb, std::size_t s) const {
    return pb.samples[s].tree != nullptr && !state[s].diverged && refused[s].empty();
  }
};

// Marks the free stations whose correspondences fall short as diverged and resets their
// poses; true when any did, so the others match again without them.
bool dropDiverged(const std::vector<int>& unknown, const std::vector<StationFigures>& now,
                  double distance, const IcpParams& params, Solve& solve) {
  bool dropped = false;
  for (std::size_t s = 0; s < unknown.size(); ++s) {
    if (unknown[s] < 0) continue;
    solve.last[s] = now[s];
    ++solve.state[s].iterations;
    const double fitness =
        static_cast<double>(now[s].matched) / static_cast<double>(now[s].sources);
    if (now[s].correspondences < params.min_correspondences || fitness < params.min_fitness) {
      solve.state[s].diverged = true;
      solve.state[s].why = std::to_string(now[s].correspondences) +
                           " accepted correspondences (fitness " + std::to_string(fitness) +
                           ") within " + std::to_string(distance) + " mm";
      solve.pose[s] = Eigen::Isometry3d::Identity();
      dropped = true;
    }
  }
  return dropped;
}

// One pass of annealed joint ICP over the stations that take part, from their current
// poses, for at most max_iterations.
void iteratePass(const Problem& pb, const IcpParams& params, Solve& solve) {
  const std::size_t stations = pb.stations;
  double distance = params.max_distance_mm;
  PairMatches matches(stations, std::vector<std::vector<Match>>(stations));
  MatchBounds bounds;
  bounds.cos_angle = std::cos(params.max_normal_angle_deg * std::numbers::pi / 180.0);
  bounds.oriented = pb.oriented;
  // Without viewpoints a wide bound lets in the far sides of plates.
  double anneal = pb.oriented ? distance : 0.0;
  for (int it = 0; it < params.max_iterations; ++it) {
    std::vector<bool> usable(stations);
    std::vector<int> unknown(stations, -1);
    int free_count = 0;
    for (std::size_t s = 0; s < stations; ++s) {
      usable[s] = solve.takesPart(pb, s);
      if (usable[s] && s != params.anchor) unknown[s] = free_count++;
    }
    bounds.distance_mm = distance;
    // While the bound is wide a quarter of the samples steer as well as all of them.
    bounds.stride = anneal > params.plane_distance_mm ? kWideStride : 1;
    findMatches(pb.samples, solve.pose, usable, bounds, params.threads, matches);
    // The point-to-plane bound follows the residuals (4.4 medians is 3 sigma for
    // Gaussian ones) once annealed, and is also the Tukey weight's cut-off.
    const double robust = std::max(anneal, 4.4 * medianAbsResidual(matches));
    const double plane_bound = std::max(params.plane_distance_mm, std::min(distance, robust));
    validateMatches(pb.samples, plane_bound, matches);
    // A station dropped out: its correspondences are stale, match again without it.
    if (dropDiverged(unknown, figures(pb.samples, matches, bounds.stride), distance, params, solve))
      continue;
    const auto steps = jointStep(
        pb.samples, solve.pose, unknown, matches, plane_bound, pb.radius,
        pb.oriented ? params.min_constraint : params.min_constraint_unoriented, params.threads);
    if (!steps) break;
    bool all_converged = true;
    double largest_step = 0.0;
    for (std::size_t s = 0; s < stations; ++s) {
      if (unknown[s] < 0) continue;
      const Eigen::Isometry3d step = increment((*steps)[s], pb.radius);
      solve.pose[s] = step * solve.pose[s];
      const Eigen::Vector3d c = solve.pose[s] * pb.samples[s].centroid;
      const double moved = (step * c - c).norm();
      largest_step = std::max(largest_step, moved);
      solve.converged[s] =
          moved < params.converged_mm && rotationDeg(step) < params.converged_deg &&
          distance <= pb.min_distance && (!pb.oriented || anneal <= params.plane_distance_mm);
      all_converged = all_converged && solve.converged[s];
    }
    if (all_converged) break;
    distance = std::max(pb.min_distance, distance * kShrink);
    if (largest_step < kAnnealStep * anneal) {
      anneal = std::max(params.plane_distance_mm, anneal * kAnnealShrink);
    }
  }
}

// Refuses the pass's stations beyond the correction bounds, else those that did not
// converge, and resets their poses; true when any was refused, so the rest go again.
// Stations beyond the bounds go first: while one is far off, the others it drags may not
// settle either, and are given another pass without it.
bool refuseStations(const Problem& pb, const IcpParams& params, const std::vector<bool>& in_pass,
                    Solve& solve) {
  std::vector<std::size_t> beyond;
  std::vector<std::size_t> unsettled;
  for (std::size_t s = 0; s < pb.stations; ++s) {
    if (s == params.anchor || !in_pass[s] || solve.state[s].diverged) continue;
    const Eigen::Vector3d c = pb.samples[s].centroid;
    const double shift = (solve.pose[s] * c - c).norm();
    const double turn = rotationDeg(solve.pose[s]);
    const std::string name = "registration: station " + std::to_string(s);
    if (shift > params.max_correction_mm || turn > params.max_correction_deg) {
      solve.refused[s] = name + ": the ICP correction of " + std::to_string(shift) + " mm and " +
                         std::to_string(turn) + " deg exceeds the bound (" +
                         std::to_string(params.max_correction_mm) + " mm, " +
                         std::to_string(params.max_correction_deg) + " deg); its transform is kept";
      beyond.push_back(s);
    } else if (!solve.converged[s]) {
      // Still moving after max_iterations: a wrong minimum as often as a slow right one.
      solve.refused[s] = name + " did not converge within " +
                         std::to_string(params.max_iterations) +
                         " iterations; its transform is kept";
      unsettled.push_back(s);
    }
  }
  if (!beyond.empty()) {
    for (std::size_t s : unsettled) solve.refused[s].clear();
  }
  bool dropped = false;
  for (std::size_t s = 0; s < pb.stations; ++s) {
    if (in_pass[s] && !solve.refused[s].empty()) {
      solve.pose[s] = Eigen::Isometry3d::Identity();
      dropped = true;
    }
  }
  return dropped;
}

// Station s's figures and, when it was applied, its correction in the scan frame.
IcpStation stationResult(std::size_t s, const Problem& pb, const IcpParams& params,
                         const Solve& solve) {
  IcpStation out;
  out.station = s;
  out.samples = pb.samples[s].points.size();
  out.anchor = s == params.anchor;
  if (out.anchor) return out;
  const StationFigures& last = solve.last[s];
  out.correspondences = last.correspondences;
  out.fitness = last.sources == 0
                    ? 0.0
                    : static_cast<double>(last.matched) / static_cast<double>(last.sources);
  out.rmse_mm = last.correspondences == 0
                    ? 0.0
                    : std::sqrt(last.sum_sq / static_cast<double>(last.correspondences));
  out.iterations = solve.state[s].iterations;
  out.converged = solve.converged[s];
  const std::string name = "registration: station " + std::to_string(s);
  if (out.samples == 0) {
    out.warnings.push_back(name + " has too few points to register; its transform is kept");
  } else if (solve.state[s].diverged) {
    out.warnings.push_back(name + " diverged (" + solve.state[s].why + "); its transform is kept");
  } else if (!solve.refused[s].empty()) {
    out.warnings.push_back(solve.refused[s]);
  } else {
    const Eigen::Vector3d c = pb.samples[s].centroid;
    const Eigen::Translation3d to_scan(pb.centre);
    out.applied = true;
    out.correction_mm = (solve.pose[s] * c - c).norm();
    out.correction_deg = rotationDeg(solve.pose[s]);
    out.correction = to_scan * solve.pose[s] * to_scan.inverse();
  }
  return out;
}

}  // namespace

IcpResult registerStations(const Cloud& cloud, const IcpParams& params) {
  const Stopwatch stopwatch;
  if (cloud.empty()) throw Error(kStage, "the scan has no points");
  IcpResult result;
  if (cloud.station.empty()) {
    validate(params, 1);
    result.stations.push_back({});
    result.stations[0].anchor = true;
    result.corrections.push_back(Eigen::Isometry3d::Identity());
    result.warnings.push_back("registration: the scan has one station; nothing to register");
    result.elapsed_ms = stopwatch.elapsedMs();
    return result;
  }
  if (cloud.station.size() != cloud.size()) {
    throw Error(kStage, "the station indices do not match the points");
  }
  const std::size_t stations =
      static_cast<std::size_t>(*std::max_element(cloud.station.begin(), cloud.station.end())) + 1;
  validate(params, stations);
  if (params.anchor >= stations) {
    throw Error(kStage, "the anchor station " + std::to_string(params.anchor) +
                            " is not one of the scan's " + std::to_string(stations));
  }
  const Problem pb = prepare(cloud, params, stations);

  // A station that does not converge or whose correction leaves the bounds is dropped and
  // the others are solved again without it: in the joint solve it pulled them along.
  Solve solve(stations);
  while (true) {
    std::vector<bool> in_pass(stations);
    for (std::size_t s = 0; s < stations; ++s) {
      in_pass[s] = solve.takesPart(pb, s);
      if (in_pass[s]) solve.pose[s] = Eigen::Isometry3d::Identity();
    }
    iteratePass(pb, params, solve);
    if (!refuseStations(pb, params, in_pass, solve)) break;
  }

  result.corrections.assign(stations, Eigen::Isometry3d::Identity());
  for (std::size_t s = 0; s < stations; ++s) {
    IcpStation& out = result.stations.emplace_back(stationResult(s, pb, params, solve));
    if (out.applied) result.corrections[s] = out.correction;
    result.warnings.insert(result.warnings.end(), out.warnings.begin(), out.warnings.end());
  }
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
