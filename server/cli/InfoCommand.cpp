#include "api/ScanInfoJson.h"
#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "engine/io/UnitsCheck.h"
#include "server/cli/Commands.h"
#include "server/cli/Console.h"
#include "server/cli/PipelineOptions.h"
#include "server/cli/Validators.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

namespace towerscan::server {
namespace {

constexpr std::uintmax_t kBigScanBytes = std::uintmax_t{32} << 20;

struct InfoOptions {
  std::string scan;
  /// Empty: the format's own units.
  std::string units;
  bool json = false;
};

std::string formatVector(const Eigen::Vector3d& v) {
  char text[96];
  std::snprintf(text, sizeof text, "[%.3f, %.3f, %.3f]", v.x(), v.y(), v.z());
  return text;
}

/// `units_problem` (if any) comes first, before the sizes it makes wrong.
void printText(const InfoOptions& options, const engine::ScanData& data,
               const std::string& units_problem) {
  const engine::Bounds bounds = engine::boundsOf(data.cloud);
  if (!units_problem.empty()) std::cout << "warning:   " << units_problem << "\n";
  std::cout << "file:      " << options.scan << "\n"
            << "format:    " << engine::formatName(data.format) << "\n"
            << "points:    " << data.cloud.size() << " finite (header: " << data.header_points
            << ", dropped NaN/Inf: " << data.dropped_nonfinite << ")\n"
            << "stations:  " << data.stations << "\n"
            << "units:     " << engine::unitsName(data.units)
            << (options.units.empty() ? " (the format's default; --units to change)" : "") << "\n"
            << "bbox min:  " << formatVector(bounds.min_mm) << " mm\n"
            << "bbox max:  " << formatVector(bounds.max_mm) << " mm\n"
            << "extent:    " << formatVector(bounds.extent_mm()) << " mm\n"
            << "read in:   " << static_cast<long>(data.elapsed_ms + 0.5) << " ms\n";
  for (std::size_t s = 0; s < data.station_origins_mm.size(); ++s) {
    std::cout << "station " << s + 1 << ": " << formatVector(data.station_origins_mm[s])
              << " mm (scanner position)\n";
  }
  for (const auto& warning : data.warnings) std::cout << "warning:   " << warning << "\n";
}

}  // namespace

void registerInfoCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<InfoOptions>();
  auto* command = app.add_subcommand(
      "info",
      "Read a scan (PLY, PCD, XYZ/PTS/CSV, PTX, LAS, E57) and print its format, points, "
      "bounding box in mm, stations (with their scanner positions, PTX and E57) and warnings");
  command->add_option("SCAN", options->scan, "The scan file")->required()->check(scanFile());
  command
      ->add_option("--units", options->units,
                   "Units of the file's coordinates, mm or m (default: m for PTX and E57, as "
                   "their formats say; mm for the others)")
      ->check(CLI::IsMember({"mm", "m"}));
  command->add_flag("--json", options->json, "Print one JSON object");
  command->callback([options, &app, &exit_code] {
    try {
      engine::ReadParams params;
      params.units = engine::parseUnits(options->units);
      // A small file is read in a blink: its progress would only be noise.
      std::error_code size_error;
      const bool big = std::filesystem::file_size(options->scan, size_error) >= kBigScanBytes;
      const Verbosity level = verbosity(app);
      Progress progress("info", big || level == Verbosity::Verbose ? level : Verbosity::Quiet);
      params.progress = progress.part("", 0.0, 1.0);
      progress.update("read", 0.0);
      const engine::ScanData data = engine::readScan(options->scan, params);
      progress.finish();
      const std::string units_problem = unitsProblem(data);
      if (options->json) {
        nlohmann::json json = api::scanInfoJson(data);
        json["units"] = engine::unitsName(data.units);
        if (!units_problem.empty())
          json["warnings"].insert(json["warnings"].begin(), units_problem);
        // Scanner positions, mm, in the frame of the points; empty when the format has none.
        json["station_origins_mm"] = nlohmann::json::array();
        for (const auto& o : data.station_origins_mm) {
          json["station_origins_mm"].push_back({o.x(), o.y(), o.z()});
        }
        std::cout << json.dump() << "\n";
      } else {
        printText(*options, data, units_problem);
      }
      exit_code = kExitOk;
    } catch (const std::exception& e) {
      std::cerr << "towerscan info: " << e.what() << "\n";
      exit_code = exitCodeFor(e);
    }
  });
}

}  // namespace towerscan::server
