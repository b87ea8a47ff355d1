#include "api/SynthJson.h"
#include "engine/core/Error.h"
#include "engine/io/PlyWriter.h"
#include "engine/io/PtxWriter.h"
#include "engine/synth/SegmentSynth.h"
#include "server/cli/Commands.h"
#include "server/cli/Progress.h"
#include "server/cli/Validators.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>
#include <vector>

namespace towerscan::server {
namespace {

struct SynthOptions {
  std::string outdir;
  engine::SynthParams params;
  std::vector<double> offset_mm;
  int stations = 0;  ///< 0: not given, no PTX
  bool double_precision = false;
  /// Each station as its own PTX file in metres, with a station manifest per scan.
  bool stations_ptx = false;
  int threads = 0;
};

void writeTruth(const std::filesystem::path& path, const nlohmann::json& truth) {
  std::ofstream out(path, std::ios::trunc);
  out << truth.dump(2) << '\n';
  out.close();
  if (!out)
    throw engine::Error("synth", "cannot write " + path.string(), engine::ErrorKind::Internal);
}

// upper_s1.ptx ... (one station each, its station-to-scan transform in the header) and
// upper_stations.json, the manifest that `towerscan check` and `analyze` accept.
void writeStationFiles(const std::filesystem::path& dir, const std::string& scan,
                       const engine::SynthScan& synth) {
  nlohmann::json manifest = {{"units", "m"}, {"stations", nlohmann::json::array()}};
  const std::vector<engine::PtxStation> stations = engine::ptxStations(synth);
  for (std::size_t s = 0; s < stations.size(); ++s) {
    const std::string name = scan + "_s" + std::to_string(s + 1) + ".ptx";
    engine::writePtx(dir / name, {stations[s]}, engine::Units::Metres);
    manifest["stations"].push_back({{"file", name}});
  }
  writeTruth(dir / (scan + "_stations.json"), manifest);
}

void run(const SynthOptions& options, Progress& progress, Verbosity verbosity) {
  engine::SynthParams params = options.params;
  if (!options.offset_mm.empty()) {
    params.offset_mm = {options.offset_mm[0], options.offset_mm[1], options.offset_mm[2]};
  }
  if (options.stations > 0) params.stations = options.stations;
  params.threads = options.threads > 0
                       ? options.threads
                       : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  progress.update("synthesize", 0.0);
  const engine::SynthPair pair = engine::synthesizePair(params);
  const std::filesystem::path dir(options.outdir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw engine::Error("synth", "cannot create " + dir.string() + ": " + ec.message());

  api::SynthFiles files;
  engine::PlyWriteParams ply;
  ply.double_precision = options.double_precision;
  progress.update("write " + files.upper_ply, 0.7);
  engine::writePly(dir / files.upper_ply, pair.upper.cloud, ply);
  progress.update("write " + files.lower_ply, 0.8);
  engine::writePly(dir / files.lower_ply, pair.lower.cloud, ply);
  if (options.stations > 0) {
    progress.update("write PTX", 0.9);
    files.upper_ptx = "upper.ptx";
    files.lower_ptx = "lower.ptx";
    engine::writePtx(dir / files.upper_ptx, engine::ptxStations(pair.upper), engine::Units::Metres);
    engine::writePtx(dir / files.lower_ptx, engine::ptxStations(pair.lower), engine::Units::Metres);
  }
  if (options.stations_ptx) {
    progress.update("write station PTX files", 0.95);
    writeStationFiles(dir, "upper", pair.upper);
    writeStationFiles(dir, "lower", pair.lower);
  }
  writeTruth(dir / "truth.json", api::synthTruthJson(pair, params, files));
  progress.finish();

  std::printf(
      "synth %s: upper.ply (segment N) %zu points, lower.ply (segment N+1) %zu points%s, corner "
      "errors %.1f-%.1f mm in truth.json, %.1f s\n",
      dir.string().c_str(), pair.upper.cloud.size(), pair.lower.cloud.size(),
      options.stations > 0 ? ", upper.ptx and lower.ptx" : "", pair.min_error_mm, pair.max_error_mm,
      pair.elapsed_ms / 1000.0);
  if (verbosity != Verbosity::Quiet) {
    for (const auto& w : pair.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
}

}  // namespace

void registerSynthCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "synth", "write a synthetic scan pair (segment N and N+1 stacked on it) with truth.json");
  auto options = std::make_shared<SynthOptions>();
  engine::SynthParams& p = options->params;
  command->add_option("OUTDIR", options->outdir, "folder for upper.ply, lower.ply, truth.json")
      ->required();
  command->add_option("--points", p.points, "points per scan, approximately")
      ->check(atLeast(1, ""))
      ->capture_default_str();
  command->add_option("--seed", p.seed, "random seed")->capture_default_str();
  command->add_option("--chamfer-mm", p.chamfer_mm, "45-degree chamfer of the outer corners")
      ->capture_default_str();
  command->add_option("--yaw-deg", p.yaw_deg, "turn about the vertical")->capture_default_str();
  command->add_option("--tilt-deg", p.tilt_deg, "tilt about the design x axis")
      ->capture_default_str();
  command->add_option("--offset-mm", options->offset_mm, "X Y Z shift of everything, mm")
      ->expected(3);
  command->add_option("--noise-mm", p.noise_mm, "range noise, 1 sigma")
      ->check(atLeast(0, "mm"))
      ->capture_default_str();
  command->add_option("--outliers", p.outlier_fraction, "share of uniform outliers")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command
      ->add_option("--registration-mm", p.registration_mm,
                   "registration error between stations (rigid, per station)")
      ->capture_default_str();
  command->add_option("--stations", options->stations,
                      "scanner stations per scan (default 4); also writes upper.ptx, lower.ptx "
                      "in metres");
  command->add_flag("--both-faces", p.both_faces,
                    "scan each segment whole: elevated and low stations, both end faces");
  command->add_flag("--double", options->double_precision, "double x, y, z in the PLY files");
  command->add_flag("--stations-ptx", options->stations_ptx,
                    "also write each station as its own PTX in metres (upper_s1.ptx, ...) with "
                    "the manifests upper_stations.json and lower_stations.json");
  command->add_option("--threads", options->threads, "threads (default: all cores)")
      ->check(atLeast(0, ""));
  command->footer(
      "upper.ply is segment N, whose upper face is checked: the first argument of `towerscan "
      "check`; lower.ply is segment N+1, the second. See docs/SYNTH.md.");
  command->callback([options, &app, &exit_code] {
    try {
      const Verbosity level = verbosity(app);
      Progress progress("synth", level);
      run(*options, progress, level);
      exit_code = kExitOk;
    } catch (const std::exception& e) {
      std::cerr << "towerscan synth: " << e.what() << '\n';
      exit_code = kExitFailure;
    }
  });
}

}  // namespace towerscan::server
