#pragma once
/// Reading scan files of every supported format into one engine::Cloud.

#include "engine/core/Cloud.h"
#include "engine/core/Progress.h"
#include "engine/io/Units.h"

#include <Eigen/Core>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::engine {

enum class ScanFormat { Ply, Pcd, Xyz, Pts, Csv, Ptx, Las, Laz, E57 };

/// Lower-case name: "ply", "pcd", "xyz", "pts", "csv", "ptx", "las", "laz", "e57".
[[nodiscard]] std::string_view formatName(ScanFormat format);
/// The format a file name's extension stands for (case-insensitive; .txt and .asc are XYZ).
[[nodiscard]] std::optional<ScanFormat> formatFromExtension(const std::filesystem::path& path);
/// The format the file's first bytes show. Throws Error("io", ...) for a missing or empty file
/// or content that is none of the formats.
[[nodiscard]] ScanFormat sniffFormat(const std::filesystem::path& path);

/// The units a format's coordinates are in when the caller names none: metres for PTX and
/// E57 (their formats say so), millimetres for the others.
[[nodiscard]] Units defaultUnits(ScanFormat format);

struct ReadParams {
  /// Units of the numbers in the file, or nullopt for defaultUnits(format); the cloud is
  /// always millimetres. E57 is metres whatever is asked (E57Reader.h).
  std::optional<Units> units = std::nullopt;
  /// Forced format (e.g. an upload's ?format=) instead of the extension; still confirmed by
  /// sniffing.
  std::optional<ScanFormat> format = std::nullopt;
  /// Called with stage "read" and the share of the points read so far, every 262,144 points
  /// (a few MB; PLY, PTX, XYZ/PTS/CSV and LAS); false cancels with ErrorKind::Cancelled.
  /// May be empty.
  ProgressFn progress = {};
};

struct ScanData {
  /// The finite points, millimetres, origin near the data.
  Cloud cloud;
  ScanFormat format = ScanFormat::Ply;
  /// Points the header declares (or the data lines of a headerless text file), NaN ones included.
  std::size_t header_points = 0;
  /// Points dropped because a coordinate was NaN or Inf.
  std::size_t dropped_nonfinite = 0;
  std::size_t stations = 1;
  /// The units the file's numbers were read in (ReadParams::units or the format's default).
  Units units = Units::Millimetres;
  /// Where each station's scanner stood, one per station, mm, in the frame the points are
  /// read into (after the file's own poses; absolute, not relative to cloud.origin_mm).
  /// Empty when the format carries none (PLY, PCD, XYZ/PTS/CSV, LAS).
  std::vector<Eigen::Vector3d> station_origins_mm;
  std::vector<std::string> warnings;
  double elapsed_ms = 0;
};

/// Reads a scan. The format comes from params.format, else the extension, and must agree
/// with the content (Error naming both otherwise); without either the content decides.
/// Throws Error("io.<format>", ...) naming the file, the format and the problem for bad files,
/// ErrorKind::Unsupported for LAZ. Thread-safe (no shared state).
[[nodiscard]] ScanData readScan(const std::filesystem::path& path, const ReadParams& params = {});

}  // namespace towerscan::engine
