#pragma once
/// Options and helpers shared by the `analyze` and `check` subcommands.

#include "engine/io/ScanReader.h"
#include "engine/pipeline/Analyze.h"
#include "server/cli/Console.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace towerscan::server {

struct PipelineOptions {
  /// "mm", "m", or empty for each format's own (engine::defaultUnits); a manifest naming
  /// other units than a given --units is an error.
  std::string units;
  std::string method = "multiscale";
  std::string corners = "linefit";
  /// 0 means every hardware thread.
  int threads = 0;
  std::uint64_t seed = 1;
  /// NAME=VALUE settings of analysis parameters (service::setAnalysisParam).
  std::vector<std::string> params;
  bool json = false;
  /// Station refinement: "none" or "icp".
  std::string register_method = "none";
};

/// Adds --units, --method, --corners, --param, --seed, --threads, --json and --register to
/// `command`.
void addPipelineOptions(CLI::App& command, PipelineOptions& options);

/// Throws engine::Error("params", …) on a --param that names no parameter or has a bad value.
[[nodiscard]] engine::AnalysisParams analysisParams(const PipelineOptions& options);
[[nodiscard]] engine::Execution execution(const PipelineOptions& options);

/// The --units fix for a scan whose size cannot be a tower segment in the units it was read
/// in (engine::doubtUnits), or "" when its size is plausible.
[[nodiscard]] std::string unitsProblem(const engine::ScanData& data);

/// Reads and analyses one scan as the part [from, to] of the command's work in `progress`,
/// its stages named "`label`: stage" (just "stage" for an empty label). Read warnings are
/// added to the analysis warnings; when verbose, every warning is also noted as it comes.
/// Throws engine::Error from any stage.
[[nodiscard]] engine::ScanAnalysis readAndAnalyze(const std::filesystem::path& scan,
                                                  const PipelineOptions& options,
                                                  const engine::AnalysisParams& params,
                                                  const engine::Execution& execution,
                                                  Progress& progress, const std::string& label,
                                                  double from, double to);

/// One scan's analysis and, for several stations, its `stations` report section.
struct StationsAnalysis {
  engine::ScanAnalysis analysis;
  /// Null for a single file read without registration.
  nlohmann::json stations;
};

/// As readAndAnalyze, for a scan given as station files or one station manifest
/// (api::stationList); a single file without --register reads as readAndAnalyze does.
/// Throws engine::Error naming the file or manifest.
[[nodiscard]] StationsAnalysis readAndAnalyzeStations(const std::vector<std::string>& scans,
                                                      const PipelineOptions& options,
                                                      const engine::AnalysisParams& params,
                                                      const engine::Execution& execution,
                                                      Progress& progress, const std::string& label,
                                                      double from, double to);

}  // namespace towerscan::server
