// Station refinement after the alpha-shape paper (Sec. 2.1): the stations are first put
// into one frame by their target-based transforms (eq. 1), then each is refined against
// the merged others by point-to-plane ICP whose correspondences are validated by
// distance, normal angle and one-to-one uniqueness, in a few rounds over all stations so
// that each sees the others' refined positions (the anchor station stays fixed).
#include "engine/registration/Icp.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/preprocess/VoxelDownsample.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <pcl/features/normal_3d_omp.h>
#include <pcl/point_types.h>
#include <pcl/registration/correspondence_estimation.h>
#include <pcl/registration/correspondence_rejection_distance.h>
#include <pcl/registration/correspondence_rejection_one_to_one.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "registration";
// Each iteration narrows the correspondence distance by this factor.
constexpr double kShrink = 0.7;

using PclCloud = pcl::PointCloud<pcl::PointNormal>;

double degrees(double radians) {
  return radians * 180.0 / std::numbers::pi;
}

double rotationDeg(const Eigen::Isometry3d& t) {
  return degrees(Eigen::AngleAxisd(t.linear()).angle());
}

// Downsampled points of one station, centred on the scan's sample centre, with normals.
struct Samples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

void validate(const IcpParams& p) {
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
  if (p.max_iterations < 1 || p.rounds < 1) {
    throw Error(kStage, "max_iterations and rounds must be at least 1");
  }
  if (!positive(p.max_correction_mm) || !positive(p.max_correction_deg)) {
    throw Error(kStage, "the correction bounds must be positive");
  }
}

std::vector<Samples> sampleStations(const Cloud& cloud, std::size_t stations, double leaf_mm,
                                    const Eigen::Vector3d& local_centre, const IcpParams& params) {
  std::vector<std::vector<std::uint32_t>> members(stations);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    members[cloud.station[i]].push_back(static_cast<std::uint32_t>(i));
  }
  std::vector<Cloud> sampled(stations);
  for (std::size_t s = 0; s < stations; ++s) {
    if (members[s].empty()) continue;
    VoxelParams voxel;
    voxel.leaf_mm = leaf_mm;
    voxel.record_point_voxel = false;
    voxel.threads = params.threads;
    sampled[s] = voxelDownsample(selectPoints(cloud, members[s]), voxel).cloud;
  }

  std::vector<Samples> out(stations);
  for (std::size_t s = 0; s < stations; ++s) {
    const Cloud& c = sampled[s];
    if (c.size() < 3) continue;
    PclCloud::Ptr pcl_cloud(new PclCloud);
    pcl_cloud->resize(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3f p = (c.points[i].cast<double>() - local_centre).cast<float>();
      (*pcl_cloud)[i].x = p.x();
      (*pcl_cloud)[i].y = p.y();
      (*pcl_cloud)[i].z = p.z();
    }
    pcl::NormalEstimationOMP<pcl::PointNormal, pcl::PointNormal> ne;
    ne.setNumberOfThreads(static_cast<unsigned>(std::max(params.threads, 1)));
    ne.setInputCloud(pcl_cloud);
    ne.setSearchMethod(
        pcl::search::KdTree<pcl::PointNormal>::Ptr(new pcl::search::KdTree<pcl::PointNormal>));
    ne.setKSearch(params.normal_neighbours);
    PclCloud with_normals;
    ne.compute(with_normals);
    Samples& samples = out[s];
    for (std::size_t i = 0; i < c.size(); ++i) {
      const auto& n = with_normals[i];
      if (!std::isfinite(n.normal_x) || !std::isfinite(n.normal_y) || !std::isfinite(n.normal_z))
        continue;
      const auto& p = (*pcl_cloud)[i];
      samples.points.emplace_back(p.x, p.y, p.z);
      samples.normals.emplace_back(n.normal_x, n.normal_y, n.normal_z);
      samples.centroid += samples.points.back();
    }
    if (!samples.points.empty()) samples.centroid /= static_cast<double>(samples.points.size());
  }
  return out;
}

void append(PclCloud& out, const Samples& samples, const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.linear();
  for (std::size_t i = 0; i < samples.points.size(); ++i) {
    const Eigen::Vector3d p = t * samples.points[i];
    const Eigen::Vector3d n = r * samples.normals[i];
    pcl::PointNormal q;
    q.x = static_cast<float>(p.x());
    q.y = static_cast<float>(p.y());
    q.z = static_cast<float>(p.z());
    q.normal_x = static_cast<float>(n.x());
    q.normal_y = static_cast<float>(n.y());
    q.normal_z = static_cast<float>(n.z());
    out.push_back(q);
  }
}

// The linearised point-to-plane step (Low 2004) about the source centroid, solved only
// in the well-constrained directions: stations that share nothing but parallel planes
// cannot fix the slide along them, and PCL's TransformationEstimationPointToPlaneLLS
// would move them there by noise. Rotations are scaled by the samples' radius so all six
// unknowns are in mm. Returns nullopt when nothing is constrained.
std::optional<Eigen::Isometry3d> pointToPlaneStep(const PclCloud& source, const PclCloud& target,
                                                  const pcl::Correspondences& matches,
                                                  double min_constraint) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& m : matches)
    c += source[static_cast<std::size_t>(m.index_query)].getVector3fMap().cast<double>();
  c /= static_cast<double>(matches.size());
  double radius_sq = 0.0;
  for (const auto& m : matches) {
    radius_sq +=
        (source[static_cast<std::size_t>(m.index_query)].getVector3fMap().cast<double>() - c)
            .squaredNorm();
  }
  const double radius = std::max(std::sqrt(radius_sq / static_cast<double>(matches.size())), 1.0);
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  Matrix6d ata = Matrix6d::Zero();
  Vector6d atb = Vector6d::Zero();
  for (const auto& m : matches) {
    const auto& a = source[static_cast<std::size_t>(m.index_query)];
    const auto& b = target[static_cast<std::size_t>(m.index_match)];
    const Eigen::Vector3d p = a.getVector3fMap().cast<double>() - c;
    const Eigen::Vector3d q = b.getVector3fMap().cast<double>() - c;
    const Eigen::Vector3d n = b.getNormalVector3fMap().cast<double>();
    Vector6d row;
    row << p.cross(n) / radius, n;
    ata += row * row.transpose();
    atb += row * n.dot(q - p);
  }
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(ata);
  const double strongest = eig.eigenvalues().maxCoeff();
  if (!(strongest > 0.0)) return std::nullopt;
  Vector6d x = Vector6d::Zero();
  for (int k = 0; k < 6; ++k) {
    const double lambda = eig.eigenvalues()[k];
    if (lambda < min_constraint * strongest) continue;
    const Vector6d v = eig.eigenvectors().col(k);
    x += v * (v.dot(atb) / lambda);
  }
  const Eigen::Vector3d w = x.head<3>() / radius;
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  if (w.norm() > 0.0)
    step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  // About c: p' = R (p - c) + c + t.
  step.translation() = c - step.linear() * c + x.tail<3>();
  return step;
}

struct IcpRun {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  std::size_t correspondences = 0;
  double fitness = 0.0;
  double rmse_mm = 0.0;
  int iterations = 0;
  bool converged = false;
  bool diverged = false;
  std::string why;
};

IcpRun icp(const Samples& source, const PclCloud::ConstPtr& target, Eigen::Isometry3d start,
           const IcpParams& params) {
  IcpRun run;
  run.transform = start;
  pcl::registration::CorrespondenceEstimation<pcl::PointNormal, pcl::PointNormal> estimation;
  estimation.setInputTarget(target);
  pcl::registration::CorrespondenceRejectorDistance by_distance;
  pcl::registration::CorrespondenceRejectorOneToOne one_to_one;
  const double min_cos = std::cos(params.max_normal_angle_deg * std::numbers::pi / 180.0);
  double distance = params.max_distance_mm;
  for (int it = 0; it < params.max_iterations; ++it) {
    PclCloud::Ptr moved(new PclCloud);
    append(*moved, source, run.transform);
    estimation.setInputSource(moved);
    pcl::Correspondences all;
    estimation.determineCorrespondences(all);
    by_distance.setMaximumDistance(static_cast<float>(std::max(distance, params.min_distance_mm)));
    pcl::Correspondences near;
    by_distance.getRemainingCorrespondences(all, near);
    // PCL's surface-normal rejector compares signed normals; normals of unorganised
    // station clouds have no consistent orientation, so the angle test is sign-blind.
    pcl::Correspondences aligned;
    std::vector<double> offsets;
    aligned.reserve(near.size());
    for (const auto& c : near) {
      const auto& a = (*moved)[static_cast<std::size_t>(c.index_query)];
      const auto& b = (*target)[static_cast<std::size_t>(c.index_match)];
      const double dot =
          a.normal_x * b.normal_x + a.normal_y * b.normal_y + a.normal_z * b.normal_z;
      if (std::abs(dot) < min_cos) continue;
      aligned.push_back(c);
      offsets.push_back(
          std::abs((a.x - b.x) * b.normal_x + (a.y - b.y) * b.normal_y + (a.z - b.z) * b.normal_z));
    }
    // The point-to-plane bound follows the residuals (4.4 medians is 3 sigma for Gaussian
    // ones): wrong matches on nearby parallel surfaces would otherwise bias the first
    // steps, and a station slides along its weakly constrained directions into a wrong
    // minimum it cannot leave once the bound is tight.
    double plane_bound = std::max(distance, params.plane_distance_mm);
    if (!offsets.empty()) {
      std::vector<double> sorted = offsets;
      const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
      std::nth_element(sorted.begin(), mid, sorted.end());
      plane_bound = std::min(plane_bound, std::max(params.plane_distance_mm, 4.4 * *mid));
    }
    pcl::Correspondences planar;
    planar.reserve(aligned.size());
    for (std::size_t k = 0; k < aligned.size(); ++k) {
      if (offsets[k] <= plane_bound) planar.push_back(aligned[k]);
    }
    pcl::Correspondences unique;
    one_to_one.getRemainingCorrespondences(planar, unique);
    run.iterations = it + 1;
    run.correspondences = unique.size();
    run.fitness = static_cast<double>(unique.size()) /
                  static_cast<double>(std::max<std::size_t>(source.points.size(), 1));
    double sum_sq = 0.0;
    for (const auto& c : unique) {
      const auto& a = (*moved)[static_cast<std::size_t>(c.index_query)];
      const auto& b = (*target)[static_cast<std::size_t>(c.index_match)];
      const double r =
          (a.x - b.x) * b.normal_x + (a.y - b.y) * b.normal_y + (a.z - b.z) * b.normal_z;
      sum_sq += r * r;
    }
    run.rmse_mm = unique.empty() ? 0.0 : std::sqrt(sum_sq / static_cast<double>(unique.size()));
    if (unique.size() < params.min_correspondences || run.fitness < params.min_fitness) {
      run.diverged = true;
      run.why = std::to_string(unique.size()) + " accepted correspondences (fitness " +
                std::to_string(run.fitness) + ") within " +
                std::to_string(std::max(distance, params.min_distance_mm)) + " mm";
      return run;
    }
    const auto solved = pointToPlaneStep(*moved, *target, unique, params.min_constraint);
    if (!solved || !solved->matrix().allFinite()) {
      run.diverged = true;
      run.why = "the point-to-plane solve is degenerate";
      return run;
    }
    const Eigen::Isometry3d step = *solved;
    run.transform = step * run.transform;
    const Eigen::Vector3d c = run.transform * source.centroid;
    const double moved_mm = (step * c - c).norm();
    const bool at_min = distance <= params.min_distance_mm;
    if (at_min && moved_mm < params.converged_mm && rotationDeg(step) < params.converged_deg) {
      run.converged = true;
      return run;
    }
    distance =
        std::max(std::min(params.min_distance_mm, params.plane_distance_mm), distance * kShrink);
  }
  return run;
}

}  // namespace

IcpResult registerStations(const Cloud& cloud, const IcpParams& params) {
  const Stopwatch stopwatch;
  validate(params);
  if (cloud.empty()) throw Error(kStage, "the scan has no points");
  IcpResult result;
  if (cloud.station.empty()) {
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
  if (params.anchor >= stations) {
    throw Error(kStage, "the anchor station " + std::to_string(params.anchor) +
                            " is not one of the scan's " + std::to_string(stations));
  }
  // Centred coordinates keep the float PCL clouds and the linearised solve well scaled.
  Eigen::Vector3d local_centre = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) local_centre += p.cast<double>();
  local_centre /= static_cast<double>(cloud.size());
  const Eigen::Vector3d centre = cloud.origin_mm + local_centre;

  std::vector<Eigen::Isometry3d> current(stations, Eigen::Isometry3d::Identity());
  std::vector<IcpRun> last(stations);
  std::vector<int> iterations(stations, 0);
  std::vector<bool> placed(stations, false);
  const std::vector<Samples> samples =
      sampleStations(cloud, stations, params.leaf_mm, local_centre, params);
  for (int round = 0; round < params.rounds; ++round) {
    const bool final_round = round + 1 == params.rounds;
    for (std::size_t s = 0; s < stations; ++s) {
      if (s == params.anchor || samples[s].points.empty()) continue;
      PclCloud::Ptr target(new PclCloud);
      for (std::size_t j = 0; j < stations; ++j) {
        if (j != s) append(*target, samples[j], current[j]);
      }
      if (target->size() < params.min_correspondences) continue;
      IcpRun run = icp(samples[s], target, current[s], params);
      iterations[s] += run.iterations;
      // An early round without enough overlap leaves the station to the later ones.
      if (!run.diverged) {
        current[s] = run.transform;
        placed[s] = true;
      }
      if (final_round || !run.diverged) last[s] = run;
    }
  }

  const Eigen::Translation3d to_scan(centre);
  result.stations.resize(stations);
  result.corrections.assign(stations, Eigen::Isometry3d::Identity());
  for (std::size_t s = 0; s < stations; ++s) {
    IcpStation& out = result.stations[s];
    out.station = s;
    out.samples = samples[s].points.size();
    out.anchor = s == params.anchor;
    if (out.anchor) continue;
    const IcpRun& run = last[s];
    out.fitness = run.fitness;
    out.rmse_mm = run.rmse_mm;
    out.correspondences = run.correspondences;
    out.iterations = iterations[s];
    out.converged = run.converged;
    const std::string name = "registration: station " + std::to_string(s);
    if (samples[s].points.empty()) {
      out.warnings.push_back(name + " has too few points to register; its transform is kept");
    } else if (run.diverged || !placed[s]) {
      out.warnings.push_back(name + " diverged (" + run.why + "); its transform is kept");
    } else {
      const Eigen::Vector3d c = samples[s].centroid;
      const double shift = (current[s] * c - c).norm();
      const double turn = rotationDeg(current[s]);
      if (shift > params.max_correction_mm || turn > params.max_correction_deg) {
        out.warnings.push_back(name + ": the ICP correction of " + std::to_string(shift) +
                               " mm and " + std::to_string(turn) + " deg exceeds the bound (" +
                               std::to_string(params.max_correction_mm) + " mm, " +
                               std::to_string(params.max_correction_deg) +
                               " deg); its transform is kept");
      } else {
        out.applied = true;
        out.correction_mm = shift;
        out.correction_deg = turn;
        out.correction = to_scan * current[s] * to_scan.inverse();
        result.corrections[s] = out.correction;
        if (!run.converged) {
          out.warnings.push_back(name + " did not converge within " +
                                 std::to_string(params.max_iterations) +
                                 " iterations; its last estimate is used");
        }
      }
    }
    result.warnings.insert(result.warnings.end(), out.warnings.begin(), out.warnings.end());
  }
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
