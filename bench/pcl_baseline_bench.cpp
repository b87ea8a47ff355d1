// The plain PCL pipeline of issue 3 against `check` (analyzeScan on both scans with the
// default parameters, then checkAssembly), side by side on one synthetic pair with sharp
// corners (1M points a scan by default; issue 6 also asks for 5M): times, corner accuracy
// against the truth, and the speed ratio.
// PCL pipeline: VoxelGrid → StatisticalOutlierRemoval → SACSegmentation (plane
// perpendicular to Z) → largest EuclideanClusterExtraction → ConcaveHull (α = 20 mm) →
// extremum corners. A plain pipeline has no axis-aware face search, so it is handed the
// true face height (a ±100 mm pass-through band): that favours the baseline.
// FACE_SHARE > 0 densifies both compared faces until that share of each scan lies on them
// (bench/support/DenseFaces: a uniform 60 mm plate ring inside the true outline).
// Usage: pcl_baseline_bench [POINTS=1000000] [SEED=1] [THREADS=2] [LEAF_MM=10] [FACE_SHARE=0]
#include "bench/support/DenseFaces.h"

#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/corners/ExtremumCorners.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"

#include <pcl/filters/passthrough.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/concave_hull.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <tuple>

namespace {

using namespace towerscan::engine;

/// Synthetic pairs are generated stacked, in one frame: compared as they lie.
const AssemblyParams kSite = [] {
  AssemblyParams p;
  p.mode = PlacementMode::Site;
  return p;
}();
using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

struct Timed {
  Corners corners{};
  double ms = 0.0;
  bool ok = false;
  std::string note;
};

Timed pclPipeline(const SynthScan& scan, double leaf_mm) {
  Timed out;
  const Stopwatch watch;
  PclCloud::Ptr cloud(new PclCloud);
  cloud->reserve(scan.cloud.size());
  for (const auto& p : scan.cloud.points) cloud->push_back({p.x(), p.y(), p.z()});

  PclCloud::Ptr voxels(new PclCloud);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  const auto leaf = static_cast<float>(leaf_mm);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(*voxels);

  PclCloud::Ptr clean(new PclCloud);
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(voxels);
  sor.setMeanK(50);
  sor.setStddevMulThresh(1.0);
  sor.filter(*clean);

  const double face_z = scan.face.plane.point_mm.z() - scan.cloud.origin_mm.z();
  PclCloud::Ptr band(new PclCloud);
  pcl::PassThrough<pcl::PointXYZ> pass;
  pass.setInputCloud(clean);
  pass.setFilterFieldName("z");
  pass.setFilterLimits(static_cast<float>(face_z - 100.0), static_cast<float>(face_z + 100.0));
  pass.filter(*band);

  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setAxis(Eigen::Vector3f::UnitZ());
  sac.setEpsAngle(5.0 * M_PI / 180.0);
  sac.setDistanceThreshold(5.0);
  sac.setMaxIterations(1000);
  sac.setInputCloud(band);
  pcl::PointIndices::Ptr inliers(new pcl::PointIndices);
  pcl::ModelCoefficients coefficients;
  sac.segment(*inliers, coefficients);
  if (inliers->indices.size() < 100) {
    out.note = "no plane";
    out.ms = watch.elapsedMs();
    return out;
  }
  PclCloud::Ptr plane(new PclCloud(*band, inliers->indices));

  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(plane);
  std::vector<pcl::PointIndices> clusters;
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(60.0);
  ec.setMinClusterSize(100);
  ec.setSearchMethod(tree);
  ec.setInputCloud(plane);
  ec.extract(clusters);
  if (clusters.empty()) {
    out.note = "no cluster";
    out.ms = watch.elapsedMs();
    return out;
  }
  PclCloud::Ptr face(new PclCloud(*plane, clusters.front().indices));  // largest first

  PclCloud hull;
  pcl::ConcaveHull<pcl::PointXYZ> concave;
  concave.setInputCloud(face);
  concave.setAlpha(20.0);
  concave.setDimension(2);
  concave.reconstruct(hull);

  // Extremum corners in a frame on the fitted plane, x along scan X (yaw 0 here).
  CornerInput input;
  input.plane.normal =
      Eigen::Vector3d(coefficients.values[0], coefficients.values[1], coefficients.values[2])
          .normalized();
  if (input.plane.normal.z() < 0) input.plane.normal = -input.plane.normal;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : hull) centroid += scan.cloud.world(LocalPoint(p.x, p.y, p.z));
  centroid /= static_cast<double>(std::max<std::size_t>(hull.size(), 1));
  input.plane.point_mm = centroid;
  input.frame.origin_mm = centroid;
  input.frame.z_axis = input.plane.normal;
  input.frame.x_axis = (Eigen::Vector3d::UnitX() -
                        Eigen::Vector3d::UnitX().dot(input.plane.normal) * input.plane.normal)
                           .normalized();
  input.frame.y_axis = input.frame.z_axis.cross(input.frame.x_axis);
  for (const auto& p : hull) {
    input.outer_boundary_mm.push_back(
        input.frame.toPlan(scan.cloud.world(LocalPoint(p.x, p.y, p.z))));
  }
  try {
    out.corners = extremumCorners(input, {}).corners;
    out.ok = true;
  } catch (const Error& e) {
    out.note = e.what();
  }
  out.ms = watch.elapsedMs();
  return out;
}

double worstCorner(const Corners& corners, const FaceTruth& truth) {
  double worst = 0.0;
  for (std::size_t c = 0; c < 4; ++c) {
    worst = std::max(worst, (corners[c].position_mm - truth.corners_mm[c]).norm());
  }
  return worst;
}

double worstErrorDeviation(const Corners& upper, const Corners& lower, const SynthPair& pair) {
  double worst = 0.0;
  for (std::size_t c = 0; c < 4; ++c) {
    const double e = (lower[c].position_mm - upper[c].position_mm).norm();
    worst = std::max(worst, std::abs(e - pair.errors[c].error_mm));
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const std::size_t points = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1'000'000;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const double leaf_mm = argc > 4 ? std::atof(argv[4]) : 10.0;
  const double face_share = argc > 5 ? std::atof(argv[5]) : 0.0;
  SynthParams synth;
  synth.points = points;
  synth.seed = seed;
  synth.threads = threads;
  SynthPair pair = synthesizePair(synth);
  towerscan::bench::densifyPair(pair, face_share, seed);
  std::printf(
      "pcl_baseline_bench: sharp pair, %zu + %zu points (face share %.2f), seed %llu, %d threads\n",
      pair.upper.cloud.size(), pair.lower.cloud.size(), face_share,
      static_cast<unsigned long long>(seed), threads);

  const Timed pcl_upper = pclPipeline(pair.upper, leaf_mm);
  const Timed pcl_lower = pclPipeline(pair.lower, leaf_mm);
  const double pcl_ms = pcl_upper.ms + pcl_lower.ms;
  std::printf("PCL   : %8.0f ms (upper %.0f, lower %.0f)", pcl_ms, pcl_upper.ms, pcl_lower.ms);
  if (pcl_upper.ok && pcl_lower.ok) {
    std::printf("  max corner deviation %.2f mm, max error deviation %.2f mm\n",
                std::max(worstCorner(pcl_upper.corners, pair.upper.face),
                         worstCorner(pcl_lower.corners, pair.lower.face)),
                worstErrorDeviation(pcl_upper.corners, pcl_lower.corners, pair));
  } else {
    std::printf("\n");
  }
  for (const auto& [name, run, truth] : {std::tuple{"upper", &pcl_upper, &pair.upper.face},
                                         std::tuple{"lower", &pcl_lower, &pair.lower.face}}) {
    if (run->ok) {
      std::printf("  %s face: max corner deviation %.2f mm\n", name,
                  worstCorner(run->corners, *truth));
    } else {
      std::printf("  %s face failed: %s\n", name, run->note.c_str());
    }
  }

  const AnalysisParams params;
  const Execution run{.threads = threads};
  const Stopwatch watch;
  try {
    const ScanAnalysis upper = analyzeScan(pair.upper.cloud, params, run);
    const ScanAnalysis lower = analyzeScan(pair.lower.cloud, params, run);
    if (!upper.upper || !lower.lower) throw Error("bench", "a face is missing");
    const AssemblyReport report = checkAssembly(*upper.upper, *lower.lower, kSite);
    const double ours_ms = watch.elapsedMs();
    double worst_error = 0.0;
    for (std::size_t c = 0; c < 4; ++c) {
      worst_error =
          std::max(worst_error, std::abs(report.pairs[c].error_mm - pair.errors[c].error_mm));
    }
    std::printf("check : %8.0f ms  max corner deviation %.2f mm, max error deviation %.2f mm\n",
                ours_ms,
                std::max(worstCorner(upper.upper->corners, pair.upper.face),
                         worstCorner(lower.lower->corners, pair.lower.face)),
                worst_error);
    for (const auto* a : {&upper, &lower}) {
      std::printf("  denoising leaf %.0f mm, stages:", a->denoise_leaf_mm);
      for (const auto& t : a->timings) std::printf(" %s %.0f ms;", t.stage.c_str(), t.elapsed_ms);
      std::printf("\n");
    }
    std::printf("speed-up: %.1fx (target >= 30x)\n", pcl_ms / ours_ms);
  } catch (const Error& e) {
    std::printf("check : failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
