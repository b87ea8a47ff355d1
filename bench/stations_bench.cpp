// Multi-station ICP figures for docs/ACCURACY.md ("Multi-station"): a synthetic scan's
// stations 2..K moved by a random rigid error (a shift of SHIFT_MM and a turn of TURN_DEG
// about the scan centre), then refined against the others; prints the largest point
// displacement from the true position before and after, the per-station ICP figures, and
// the upper-face corner offsets from those of the unperturbed scan.
//   stations_bench [POINTS] [SHIFT_MM] [TURN_DEG] [SEED] [blind]
// (blind: without the stations' viewpoints, unoriented normals). Environment, for the
// sparse and scene variants in the docs: ICP_LEAF, ICP_MIND, ICP_MINC, ICP_IT set IcpParams'
// leaf_mm, min_distance_mm, min_constraint, max_iterations; ICP_CLUTTER, ICP_SYNTHSEED,
// ICP_YAW set SynthParams' clutter_objects, seed, yaw_deg.
#include "engine/pipeline/Analyze.h"
#include "engine/registration/Icp.h"
#include "engine/registration/Stations.h"
#include "engine/synth/SegmentSynth.h"

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <random>
#include <string>

using namespace towerscan::engine;

namespace {

double largestDisplacement(const Cloud& a, const Cloud& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, (a.world(i) - b.world(i)).norm());
  }
  return worst;
}

// The same, per station.
std::vector<double> stationDisplacements(const Cloud& a, const Cloud& b, std::size_t stations) {
  std::vector<double> worst(stations, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    double& w = worst[a.station[i]];
    w = std::max(w, (a.world(i) - b.world(i)).norm());
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t points = argc > 1 ? std::stoul(argv[1]) : 2'000'000;
  const double shift_mm = argc > 2 ? std::stod(argv[2]) : 20.0;
  const double turn_deg = argc > 3 ? std::stod(argv[3]) : 0.2;
  const std::uint64_t seed = argc > 4 ? std::stoull(argv[4]) : 1;
  SynthParams synth;
  synth.points = points;
  synth.seed = 1;
  synth.threads = 2;
  if (const char* v = std::getenv("ICP_CLUTTER")) synth.clutter_objects = std::stoi(v);
  if (const char* v = std::getenv("ICP_SYNTHSEED")) synth.seed = std::stoull(v);
  if (const char* v = std::getenv("ICP_YAW")) synth.yaw_deg = std::stod(v);
  const SynthPair pair = synthesizePair(synth);
  const Cloud& truth = pair.upper.cloud;
  Cloud cloud = truth;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Bounds bounds = boundsOf(truth);
  const Eigen::Vector3d centre = bounds.min_mm + 0.5 * bounds.extent_mm();
  std::vector<Eigen::Isometry3d> moves(pair.upper.stations.size(), Eigen::Isometry3d::Identity());
  for (std::size_t s = 1; s < moves.size(); ++s) {
    const Eigen::Vector3d axis = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
    const Eigen::Vector3d shift =
        Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized() * shift_mm;
    moves[s] = Eigen::Translation3d(centre + shift) *
               Eigen::AngleAxisd(turn_deg * std::numbers::pi / 180.0, axis) *
               Eigen::Translation3d(-centre);
  }
  applyStationCorrections(cloud, moves);
  std::printf(
      "%zu points, %zu stations, perturbed by %.1f mm and %.2f deg: largest error %.2f mm\n",
      cloud.size(), moves.size(), shift_mm, turn_deg, largestDisplacement(cloud, truth));
  IcpParams params;
  params.threads = 2;
  // Each station's position as given: the perturbed transform moved it too.
  for (std::size_t s = 0; s < moves.size(); ++s) {
    params.viewpoints_mm.push_back(moves[s] * pair.upper.stations[s].position_mm);
  }
  if (argc > 5 && std::string(argv[5]) == "blind") params.viewpoints_mm.clear();
  if (const char* v = std::getenv("ICP_MINC")) params.min_constraint = std::stod(v);
  if (const char* v = std::getenv("ICP_LEAF")) params.leaf_mm = std::stod(v);
  if (const char* v = std::getenv("ICP_MIND")) params.min_distance_mm = std::stod(v);
  if (const char* v = std::getenv("ICP_IT")) params.max_iterations = std::stoi(v);
  const std::clock_t cpu = std::clock();
  const IcpResult icp = registerStations(cloud, params);
  const double cpu_s = static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC;
  applyStationCorrections(cloud, icp.corrections);
  for (const auto& st : icp.stations) {
    std::printf(
        "station %zu: samples %zu fitness %.3f rmse %.2f mm correction %.2f mm %.3f deg "
        "iterations %d converged %d applied %d\n",
        st.station, st.samples, st.fitness, st.rmse_mm, st.correction_mm, st.correction_deg,
        st.iterations, st.converged ? 1 : 0, st.applied ? 1 : 0);
  }
  const std::vector<double> left = stationDisplacements(cloud, truth, moves.size());
  for (std::size_t s = 0; s < left.size(); ++s) {
    std::printf("station %zu: largest error after ICP %.2f mm\n", s, left[s]);
  }
  for (const auto& w : icp.warnings) std::printf("warning: %s\n", w.c_str());
  std::printf("after ICP (%.1f s, %.1f s CPU): largest error %.2f mm\n", icp.elapsed_ms / 1000.0,
              cpu_s, largestDisplacement(cloud, truth));
  const AnalysisParams analysis;
  const ScanAnalysis a = analyzeScan(truth, analysis, {.threads = 2});
  const ScanAnalysis b = analyzeScan(cloud, analysis, {.threads = 2});
  if (a.upper && b.upper) {
    for (std::size_t c = 0; c < 4; ++c) {
      std::printf("corner %zu: %.2f mm from the unperturbed scan's\n", c,
                  (a.upper->corners[c].position_mm - b.upper->corners[c].position_mm).norm());
    }
  }
  return EXIT_SUCCESS;
}
