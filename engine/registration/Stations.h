#pragma once
/// One scan from several station files: each file read, moved into the scan frame by its
/// transform, merged into one cloud with a station index per point, optionally refined
/// by ICP (engine/registration/Icp.h).

#include "engine/core/Cloud.h"
#include "engine/io/ScanReader.h"
#include "engine/registration/Icp.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

/// The rigid motion a 4×4 matrix (column-vector convention, p' = M · p) stands for, its
/// translation scaled by `mm_per_unit`. Throws Error("registration", ...) naming `what`
/// when the last row is not 0 0 0 1, an entry is not finite, the rotation part is not
/// orthonormal within 1e-5 or is a reflection.
[[nodiscard]] Eigen::Isometry3d rigidTransform(const Eigen::Matrix4d& matrix, double mm_per_unit,
                                               const std::string& what);

/// One station file of a scan.
struct StationFile {
  std::filesystem::path path;
  /// Shown in messages and reports instead of the path (e.g. the client's file name).
  std::string label;
  /// Forced format, as ReadParams::format.
  std::optional<ScanFormat> format;
  /// Station file to scan frame, p_scan = M · p_file, translation in the scan's units
  /// (StationsParams::units, else the file's own).
  /// Applied after the poses a PTX or E57 file carries itself; none means identity.
  std::optional<Eigen::Matrix4d> transform;
};

struct StationsParams {
  /// Units of every station file (one scan has one unit), or nullopt for each file's format
  /// default (ReadParams::units).
  std::optional<Units> units = std::nullopt;
  /// Refine the stations by ICP after merging.
  bool register_icp = false;
  IcpParams icp;
};

/// One station of the merged scan (a file with several stations gives several).
struct StationReport {
  std::size_t index = 0;  ///< station index in the merged cloud
  std::size_t file = 0;   ///< index into the file list
  std::string label;
  std::size_t station_in_file = 0;
  std::size_t points = 0;
  /// The file's transform as applied, scan frame, mm (identity when none was given).
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  /// Where the scanner stood, scan frame, mm (the file's position moved by `transform` and
  /// any ICP correction), when the file carries it (PTX, E57).
  std::optional<Eigen::Vector3d> origin_mm;
  /// ICP refinement, when it ran.
  std::optional<IcpStation> icp;
};

struct StationsScan {
  /// The merged cloud (station index per point when more than one station) and the read
  /// figures summed over the files; `format` is the first file's; station_origins_mm in
  /// the scan frame when every station has one, else empty.
  ScanData data;
  std::vector<StationReport> stations;
  /// Set when StationsParams::register_icp.
  std::optional<IcpResult> registration;
  std::vector<std::string> warnings;
  double elapsed_ms = 0.0;
};

/// Reads `files` in order, applies their transforms, merges them and, when asked, refines
/// every station against the others (the first station stays fixed and defines the
/// frame). When every station has a scanner position (ScanData::station_origins_mm: PTX
/// and E57) and params.icp has no viewpoints, those positions, moved by the file's
/// transform, are passed to ICP. Throws Error naming the file for an unreadable file or a
/// bad transform, and Error("registration", ...) for an empty list or more than 65535
/// stations.
[[nodiscard]] StationsScan readStations(const std::vector<StationFile>& files,
                                        const StationsParams& params);

/// Moves the points of each station s by `corrections[s]` (scan frame, mm), in double
/// around the cloud's origin. A cloud without station indices is station 0.
/// Throws Error("registration", ...) when a station has no correction.
void applyStationCorrections(Cloud& cloud, const std::vector<Eigen::Isometry3d>& corrections);

}  // namespace towerscan::engine
