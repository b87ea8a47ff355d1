#include "server/cli/PipelineOptions.h"

#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "engine/io/Units.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>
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
                                    const engine::AnalysisParams& params,
                                    const std::string& label) {
  const bool live = isatty(fileno(stderr)) != 0;
  const auto report = [&](std::string_view stage, double progress) {
    const int percent = static_cast<int>(100.0 * progress);
    if (live) {
      std::cerr << "\r" << label << ": " << stage << " " << percent << " %\x1b[K" << std::flush;
    } else {
      std::cerr << label << ": " << stage << " " << percent << " %\n";
    }
    return true;
  };
  report("read", 0.0);
  engine::ReadParams read;
  read.units = *engine::parseUnits(options.units);
  engine::ScanData data = engine::readScan(scan, read);
  engine::ScanAnalysis analysis = engine::analyzeScan(data.cloud, params, report);
  if (live) std::cerr << "\r\x1b[K" << std::flush;
  analysis.warnings.insert(analysis.warnings.begin(), data.warnings.begin(), data.warnings.end());
  return analysis;
}

}  // namespace towerscan::server
