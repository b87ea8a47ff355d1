// `towerscan synth-tower OUTDIR --segments 30`: a synthetic tower (engine/synth/TowerSynth.h),
// one PLY per segment (segment_01.ply, bottom first) and truth.json.
#include "api/ErectionJson.h"
#include "engine/core/Error.h"
#include "engine/io/PlyWriter.h"
#include "engine/synth/TowerSynth.h"
#include "server/cli/Commands.h"
#include "server/cli/Console.h"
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

struct SynthTowerOptions {
  std::string outdir;
  engine::TowerSynthParams params;
  int threads = 0;
  bool same_frame = false;
};

std::string fileName(std::size_t index, std::size_t count) {
  const int width = count >= 100 ? 3 : 2;
  char buf[32];
  std::snprintf(buf, sizeof buf, "segment_%0*zu.ply", width, index + 1);
  return buf;
}

void run(SynthTowerOptions& o, Progress& progress) {
  engine::TowerSynthParams& p = o.params;
  p.own_frames = !o.same_frame;
  p.scan.threads = o.threads > 0
                       ? o.threads
                       : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const std::filesystem::path dir(o.outdir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw engine::Error("synth", "cannot create " + dir.string() + ": " + ec.message());
  std::vector<std::string> files;
  const double n = static_cast<double>(p.segments);
  const engine::TowerSynthTruth truth =
      engine::synthesizeTower(p, [&](std::size_t k, engine::SynthScan&& scan) {
        files.push_back(fileName(k, p.segments));
        progress.update("write " + files.back(), static_cast<double>(k + 1) / n);
        engine::writePly(dir / files.back(), scan.cloud, {});
      });
  std::ofstream out(dir / "truth.json", std::ios::trunc);
  out << api::towerTruthJson(truth, p, files).dump(2) << '\n';
  out.close();
  if (!out) throw engine::Error("synth", "cannot write " + (dir / "truth.json").string());
  progress.finish();
  std::printf(
      "wrote %zu segment scans and truth.json to %s: top offset (%.2f, %.2f) mm at %.0f mm\n",
      files.size(), dir.string().c_str(), truth.top.axis_offset_mm.x(),
      truth.top.axis_offset_mm.y(), truth.top.height_mm);
  for (const auto& w : truth.warnings) std::printf("warning: %s\n", w.c_str());
}

}  // namespace

void registerSynthTowerCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "synth-tower", "write a synthetic tower: one scan per segment, bottom first, and truth.json");
  auto options = std::make_shared<SynthTowerOptions>();
  engine::TowerSynthParams& p = options->params;
  p.scan.points = 600'000;
  command->add_option("OUTDIR", options->outdir, "folder for segment_01.ply ... and truth.json")
      ->required();
  command->add_option("--segments", p.segments, "segments in the tower")
      ->check(CLI::Range(2, 200))
      ->capture_default_str();
  command->add_option("--points", p.scan.points, "points per scan, approximately")
      ->check(atLeast(1000, ""))
      ->capture_default_str();
  command->add_option("--seed", p.scan.seed, "random seed")->capture_default_str();
  command->add_option("--noise-mm", p.scan.noise_mm, "range noise, 1 sigma")
      ->check(atLeast(0, "mm"))
      ->capture_default_str();
  command->add_option("--height-mm", p.scan.height_mm, "height of each segment")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--max-tilt-mrad", p.max_face_tilt_mrad,
                   "each end face's perpendicularity error up to this, any azimuth")
      ->check(CLI::Range(0.0, 5.0))
      ->capture_default_str();
  command
      ->add_option("--max-warp-mm", p.max_face_warp_mm,
                   "each joint's propeller warp within +-this (the mating face opposite)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  command
      ->add_option("--corner-deviation-mm", p.corner_deviation_mm,
                   "each section corner moved in plan by up to this")
      ->check(CLI::Range(0.0, 20.0))
      ->capture_default_str();
  command->add_flag(
      "--same-frame", options->same_frame,
      "every scan in its segment's design frame (default: each in a frame of its own)");
  command->add_option("--threads", options->threads, "threads (default: all cores)")
      ->check(atLeast(0, ""));
  command->footer(
      "Erect it with: towerscan erect OUTDIR/segment_*.ply --design-x ... (truth.json "
      "\"design_x\"). See docs/SYNTH.md, \"Towers\".");
  command->callback([options, &app, &exit_code] {
    try {
      Progress progress("synth-tower", verbosity(app));
      run(*options, progress);
      exit_code = kExitOk;
    } catch (const std::exception& e) {
      std::cerr << "towerscan synth-tower: " << e.what() << '\n';
      exit_code = kExitFailure;
    }
  });
}

}  // namespace towerscan::server
