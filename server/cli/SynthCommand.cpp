#include "api/SynthJson.h"
#include "engine/core/Error.h"
#include "engine/io/PlyWriter.h"
#include "engine/io/PtxWriter.h"
#include "engine/synth/SegmentSynth.h"
#include "server/cli/Commands.h"
#include "server/cli/Console.h"
#include "server/cli/Validators.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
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
  bool dense_faces = false;
  std::optional<double> face_share;
  std::optional<double> mixed_pixel_share;
  std::vector<double> upper_frame;
  std::vector<double> lower_frame;
  std::optional<std::uint64_t> own_frames;
  std::vector<double> upper_face_tilt;
  std::vector<double> lower_face_tilt;
};

/// yaw,tilt,dx,dy,dz[,tilt azimuth] (deg, deg, mm, mm, mm, deg).
engine::SynthFrame frameOf(const std::vector<double>& v) {
  engine::SynthFrame f;
  f.yaw_deg = v[0];
  f.tilt_deg = v[1];
  f.offset_mm = {v[2], v[3], v[4]};
  if (v.size() > 5) f.tilt_azimuth_deg = v[5];
  return f;
}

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
  if (options.dense_faces) params = engine::denseFaces(params);
  if (options.face_share) params.face_share = *options.face_share;
  if (options.mixed_pixel_share) params.mixed_pixel_share = *options.mixed_pixel_share;
  if (options.own_frames) params = engine::ownFrames(params, *options.own_frames);
  if (!options.upper_frame.empty()) params.upper_frame = frameOf(options.upper_frame);
  if (!options.lower_frame.empty()) params.lower_frame = frameOf(options.lower_frame);
  if (!options.upper_face_tilt.empty()) {
    params.upper_face_tilt_mrad = options.upper_face_tilt[0];
    if (options.upper_face_tilt.size() > 1)
      params.upper_face_tilt_azimuth_deg = options.upper_face_tilt[1];
  }
  if (!options.lower_face_tilt.empty()) {
    params.lower_face_tilt_mrad = options.lower_face_tilt[0];
    if (options.lower_face_tilt.size() > 1)
      params.lower_face_tilt_azimuth_deg = options.lower_face_tilt[1];
  }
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
  const auto face = static_cast<std::size_t>(engine::SynthSurface::EndFace);
  std::printf(
      "end faces: %.1f %% of upper.ply, %.1f %% of lower.ply; seated: in-plane corner errors up "
      "to %.2f mm, lean %.3f mrad, contact ratio %.3f at %.1f mm\n",
      100.0 * static_cast<double>(pair.upper.points_by_surface[face]) /
          static_cast<double>(std::max<std::size_t>(1, pair.upper.cloud.size())),
      100.0 * static_cast<double>(pair.lower.points_by_surface[face]) /
          static_cast<double>(std::max<std::size_t>(1, pair.lower.cloud.size())),
      pair.seated.max_in_plane_error_mm, pair.seated.lean_mrad, pair.seated.contact_ratio,
      pair.seated.contact_gap_mm);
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
  command->add_flag("--dense-faces", options->dense_faces,
                    "dense end faces: 30 % of the points on the faces the stations see, 2 % of "
                    "those mixed pixels at the rim (issue 14)");
  command
      ->add_option("--face-share", options->face_share,
                   "share of the points on the end faces (0: station model; --dense-faces: 0.3)")
      ->check(CLI::Range(0.0, 0.6));
  command
      ->add_option("--mixed-pixels", options->mixed_pixel_share,
                   "share of the face points that are mixed pixels at the rim (--dense-faces: "
                   "0.02)")
      ->check(CLI::Range(0.0, 0.2));
  command
      ->add_option("--upper-frame", options->upper_frame,
                   "N's scan in a frame of its own: yaw,tilt,dx,dy,dz[,tilt azimuth] (deg, mm)")
      ->delimiter(',')
      ->expected(5, 6);
  command
      ->add_option("--lower-frame", options->lower_frame,
                   "N+1's scan in a frame of its own: yaw,tilt,dx,dy,dz[,tilt azimuth]")
      ->delimiter(',')
      ->expected(5, 6);
  command->add_option("--own-frames", options->own_frames,
                      "draw both scans' frames from this seed: any yaw, 0-2 deg tilt, km offsets");
  command->add_flag("--upper-lying", p.upper_lying,
                    "segment N lies on its side (axis horizontal) on supports");
  command->add_flag("--lower-lying", p.lower_lying, "segment N+1 lies on its side");
  command
      ->add_option("--upper-face-tilt", options->upper_face_tilt,
                   "perpendicularity error of N's upper face: mrad[,azimuth deg]")
      ->delimiter(',')
      ->expected(1, 2);
  command
      ->add_option("--lower-face-tilt", options->lower_face_tilt,
                   "perpendicularity error of N+1's lower face: mrad[,azimuth deg]")
      ->delimiter(',')
      ->expected(1, 2);
  command->add_option("--upper-warp-mm", p.upper_face_warp_mm,
                      "propeller warp of N's upper face, corners +-A off its plane");
  command->add_option("--lower-warp-mm", p.lower_face_warp_mm, "warp of N+1's lower face");
  command->add_option("--twist-deg", p.twist_deg,
                      "turn of N+1's lower face against N's upper face about the axis");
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
