#include "server/cli/PipelineOptions.h"

#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "engine/io/Units.h"

#include <thread>

namespace towerscan::server {

void addPipelineOptions(CLI::App& command, PipelineOptions& options) {
  command.add_option("--units", options.units, "units of the scan files' coordinates")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  command.add_option("--method", options.method, "contour method")
      ->check(CLI::IsMember({"multiscale", "alpha", "raster"}))
      ->capture_default_str();
  command.add_option("--corners", options.corners, "corner method")
      ->check(CLI::IsMember({"linefit", "extremum"}))
      ->capture_default_str();
  command.add_option("--threads", options.threads, "threads for the engine (0 = all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command.add_flag("--json", options.json, "print the JSON report");
}

engine::AnalysisParams analysisParams(const PipelineOptions& options) {
  engine::AnalysisParams params;
  params.contour_method = options.method == "alpha"    ? engine::ContourMethod::Alpha
                          : options.method == "raster" ? engine::ContourMethod::Raster
                                                       : engine::ContourMethod::MultiscaleAlpha;
  params.corner_method = options.corners == "extremum" ? engine::CornerMethod::Extremum
                                                       : engine::CornerMethod::LineFit;
  const auto hardware = static_cast<int>(std::thread::hardware_concurrency());
  params.threads = options.threads > 0 ? options.threads : std::max(hardware, 1);
  return params;
}

engine::ScanAnalysis readAndAnalyze(const std::filesystem::path& scan,
                                    const PipelineOptions& options,
                                    const engine::AnalysisParams& params, Progress& progress,
                                    const std::string& label, double from, double to) {
  // Reading is the first tenth of a scan's part; the engine's own progress the rest.
  const double read_end = from + 0.1 * (to - from);
  const std::string prefix = label.empty() ? "" : label + ": ";
  progress.part(label, from, read_end)("read", 0.0);
  engine::ReadParams read;
  read.units = *engine::parseUnits(options.units);
  read.progress = progress.part(label, from, read_end);
  engine::ScanData data = engine::readScan(scan, read);
  progress.note(prefix + "read " + std::to_string(data.cloud.size()) + " points (" +
                std::string(engine::formatName(data.format)) + ")");
  for (const auto& w : data.warnings) progress.note(prefix + "warning: " + w);
  engine::ScanAnalysis analysis =
      engine::analyzeScan(data.cloud, params, progress.part(label, read_end, to));
  for (const auto& w : analysis.warnings) progress.note(prefix + "warning: " + w);
  for (const auto* face : {&analysis.upper, &analysis.lower}) {
    if (!face->has_value()) continue;
    for (const auto& w : (*face)->warnings) progress.note(prefix + "warning: " + w);
  }
  analysis.warnings.insert(analysis.warnings.begin(), data.warnings.begin(), data.warnings.end());
  return analysis;
}

}  // namespace towerscan::server
