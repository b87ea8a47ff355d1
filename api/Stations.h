#pragma once
/// Station lists of multi-station scans: the manifest file and 4×4 transforms in JSON.

#include "engine/io/Units.h"
#include "engine/registration/Stations.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::api {

/// The station files of one scan and the unit they share, if anything names one.
struct StationList {
  std::vector<engine::StationFile> files;
  std::optional<engine::Units> units;
};

/// A 4×4 transform from JSON: 4 rows of 4 numbers, or 16 numbers, row-major. Throws
/// Error("stations", ...) naming `what` for any other shape or a non-number.
[[nodiscard]] Eigen::Matrix4d transformFromJson(const nlohmann::json& value,
                                                const std::string& what);

/// Reads a station manifest:
/// `{"units": "m", "stations": [{"file": "s1.ptx"}, {"file": "s2.ply", "transform": [[...]]}]}`.
/// Files are relative to the manifest's folder; a station may repeat "units", which must
/// then agree with every other. Throws Error("stations", ...) naming the manifest and the
/// problem (not JSON, no stations, a missing file, mixed units, a bad transform).
[[nodiscard]] StationList readStationManifest(const std::filesystem::path& manifest);

/// The stations of a command line: one manifest (a .json file), or scan files.
[[nodiscard]] StationList stationList(const std::vector<std::string>& arguments);

}  // namespace towerscan::api
