#include "server/cli/PipelineOptions.h"

#include "api/Stations.h"
#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "engine/io/Units.h"
#include "engine/io/UnitsCheck.h"
#include "engine/registration/Stations.h"
#include "server/cli/Validators.h"
#include "service/AnalysisParamTable.h"
#include "service/StationsJson.h"

#include <thread>
#include <utility>

namespace towerscan::server {

void addPipelineOptions(CLI::App& command, PipelineOptions& options) {
  command
      .add_option("--units", options.units,
                  "units of the scan files' coordinates, mm or m (default: m for PTX and E57, "
                  "as their formats say; mm for the others)")
      ->check(CLI::IsMember({"mm", "m"}));
  command.add_option("--method", options.method, "contour method")
      ->check(CLI::IsMember({"multiscale", "alpha", "raster"}))
      ->capture_default_str();
  command.add_option("--corners", options.corners, "corner method")
      ->check(CLI::IsMember({"linefit", "extremum"}))
      ->capture_default_str();
  command
      .add_option("--param", options.params,
                  "set an analysis parameter, NAME=VALUE (repeatable); NAME as the report's "
                  "method shows it, e.g. faces.band_mm=80 (docs/REPORT.md lists them)")
      ->type_name("NAME=VALUE")
      ->check(CLI::Validator(
          [](std::string& assignment) {
            engine::AnalysisParams scratch;
            try {
              service::setAnalysisParam(scratch, assignment);
            } catch (const engine::Error& e) {
              return std::string(e.what());
            }
            return std::string();
          },
          ""));
  command.add_option("--seed", options.seed, "seed of the random stages")->capture_default_str();
  command.add_option("--threads", options.threads, "threads for the engine (0 = all)")
      ->check(atLeast(0, ""))
      ->capture_default_str();
  command.add_flag("--json", options.json, "print the JSON report");
  command
      .add_option("--register", options.register_method,
                  "refine the stations of a multi-station scan: none, or icp (each against "
                  "the others, point-to-plane)")
      ->check(CLI::IsMember({"none", "icp"}))
      ->capture_default_str();
}

engine::AnalysisParams analysisParams(const PipelineOptions& options) {
  engine::AnalysisParams params;
  params.contour_method = options.method == "alpha"    ? engine::ContourMethod::Alpha
                          : options.method == "raster" ? engine::ContourMethod::Raster
                                                       : engine::ContourMethod::MultiscaleAlpha;
  params.corner_method = options.corners == "extremum" ? engine::CornerMethod::Extremum
                                                       : engine::CornerMethod::LineFit;
  for (const auto& assignment : options.params) service::setAnalysisParam(params, assignment);
  return params;
}

engine::Execution execution(const PipelineOptions& options) {
  const auto hardware = static_cast<int>(std::thread::hardware_concurrency());
  return {.seed = options.seed,
          .threads = options.threads > 0 ? options.threads : std::max(hardware, 1)};
}

std::string unitsProblem(const engine::ScanData& data) {
  const auto doubt = engine::doubtUnits(engine::boundsOf(data.cloud).extent_mm(), data.units);
  if (!doubt) return "";
  if (!doubt->likely) return doubt->message;
  return doubt->message + "; if so, give --units " + engine::unitsName(*doubt->likely);
}

namespace {

void requirePlausibleSize(const engine::ScanData& data, const std::string& scan) {
  const std::string problem = unitsProblem(data);
  if (!problem.empty()) throw engine::Error("units", scan + ": " + problem);
}

}  // namespace

engine::ScanAnalysis readAndAnalyze(const std::filesystem::path& scan,
                                    const PipelineOptions& options,
                                    const engine::AnalysisParams& params,
                                    const engine::Execution& execution, Progress& progress,
                                    const std::string& label, double from, double to) {
  // Reading is the first tenth of a scan's part; the engine's own progress the rest.
  const double read_end = from + 0.1 * (to - from);
  const std::string prefix = label.empty() ? "" : label + ": ";
  progress.part(label, from, read_end)("read", 0.0);
  engine::ReadParams read;
  read.units = engine::parseUnits(options.units);
  read.progress = progress.part(label, from, read_end);
  engine::ScanData data = engine::readScan(scan, read);
  requirePlausibleSize(data, scan.string());
  progress.note(prefix + "read " + std::to_string(data.cloud.size()) + " points (" +
                std::string(engine::formatName(data.format)) + ")");
  for (const auto& w : data.warnings) progress.note(prefix + "warning: " + w);
  engine::ScanAnalysis analysis = engine::analyzeScan(std::move(data.cloud), params, execution,
                                                      progress.part(label, read_end, to));
  for (const auto& w : analysis.warnings) progress.note(prefix + "warning: " + w);
  for (const auto* face : {&analysis.upper, &analysis.lower}) {
    if (!face->has_value()) continue;
    for (const auto& w : (*face)->warnings) progress.note(prefix + "warning: " + w);
  }
  analysis.warnings.insert(analysis.warnings.begin(), data.warnings.begin(), data.warnings.end());
  return analysis;
}

StationsAnalysis readAndAnalyzeStations(const std::vector<std::string>& scans,
                                        const PipelineOptions& options,
                                        const engine::AnalysisParams& params,
                                        const engine::Execution& execution, Progress& progress,
                                        const std::string& label, double from, double to) {
  const bool icp = options.register_method == "icp";
  api::StationList list = api::stationList(scans);
  if (list.files.size() == 1 && !list.files[0].transform && !icp && !list.units) {
    return {
        readAndAnalyze(list.files[0].path, options, params, execution, progress, label, from, to),
        nullptr};
  }
  const std::optional<engine::Units> units = engine::parseUnits(options.units);
  if (list.units && units && *list.units != *units) {
    throw engine::Error("stations", "mixed units: --units " + options.units +
                                        " but the manifest says " +
                                        (*list.units == engine::Units::Metres ? "m" : "mm"));
  }
  const double read_end = from + 0.1 * (to - from);
  const std::string prefix = label.empty() ? "" : label + ": ";
  progress.part(label, from, read_end)("read", 0.0);
  engine::StationsParams read;
  read.units = list.units ? list.units : units;
  read.register_icp = icp;
  read.icp.threads = execution.threads;
  engine::StationsScan scan = engine::readStations(list.files, read);
  std::string scan_name = scans[0];
  for (std::size_t i = 1; i < scans.size(); ++i) scan_name += " + " + scans[i];
  requirePlausibleSize(scan.data, scan_name);
  progress.note(prefix + "read " + std::to_string(scan.data.cloud.size()) + " points from " +
                std::to_string(scan.stations.size()) + " stations in " +
                std::to_string(list.files.size()) + " files");
  for (const auto& w : scan.data.warnings) progress.note(prefix + "warning: " + w);
  engine::ScanAnalysis analysis = engine::analyzeScan(std::move(scan.data.cloud), params, execution,
                                                      progress.part(label, read_end, to));
  for (const auto& w : analysis.warnings) progress.note(prefix + "warning: " + w);
  analysis.warnings.insert(analysis.warnings.begin(), scan.data.warnings.begin(),
                           scan.data.warnings.end());
  return {std::move(analysis), service::stationsJson(scan)};
}

}  // namespace towerscan::server
