// Multi-station scans: each station file is put into the scan frame by its transform (the
// target-based registration of the alpha-shape paper, eq. 1), then optionally refined by ICP.
#include "engine/registration/Stations.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "registration";
// Rotation entries are often printed to 6 decimals; more than this is not a rotation.
constexpr double kOrthonormalTolerance = 1e-5;

// Every station's scanner position, or none when one is unknown.
std::vector<Eigen::Vector3d> allOrigins(const std::vector<StationReport>& stations) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& s : stations) {
    if (!s.origin_mm) return {};
    out.push_back(*s.origin_mm);
  }
  return out;
}

}  // namespace

Eigen::Isometry3d rigidTransform(const Eigen::Matrix4d& matrix, double mm_per_unit,
                                 const std::string& what) {
  if (!matrix.allFinite()) throw Error(kStage, what + ": the transform has a non-finite entry");
  if ((matrix.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw Error(kStage, what +
                            ": the transform's last row must be 0 0 0 1 (row-major 4x4, "
                            "translation in the last column)");
  }
  const Eigen::Matrix3d r = matrix.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > kOrthonormalTolerance) {
    throw Error(kStage, what +
                            ": the transform is not rigid: its rotation part is not "
                            "orthonormal (R^T R differs from I by " +
                            std::to_string(off) + "); scaling and shear are not allowed");
  }
  if (r.determinant() < 0.0) {
    throw Error(kStage, what + ": the transform is a reflection (determinant -1), not a rotation");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  // Re-orthonormalise the rounded entries so every point moves rigidly.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  t.linear() = svd.matrixU() * svd.matrixV().transpose();
  t.translation() = matrix.topRightCorner<3, 1>() * mm_per_unit;
  return t;
}

void applyStationCorrections(Cloud& cloud, const std::vector<Eigen::Isometry3d>& corrections) {
  const bool indexed = !cloud.station.empty();
  // Local points move by R p + (R o + t - o): the large origin never enters a float.
  std::vector<Eigen::Matrix3f> rotation;
  std::vector<Eigen::Vector3f> shift;
  for (const auto& t : corrections) {
    rotation.push_back(t.linear().cast<float>());
    shift.push_back((t * cloud.origin_mm - cloud.origin_mm).cast<float>());
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::size_t s = indexed ? cloud.station[i] : 0;
    if (s >= corrections.size()) {
      throw Error(kStage, "station " + std::to_string(s) + " has no correction");
    }
    cloud.points[i] = rotation[s] * cloud.points[i] + shift[s];
  }
}

StationsScan readStations(const std::vector<StationFile>& files, const StationsParams& params) {
  const Stopwatch stopwatch;
  if (files.empty()) throw Error(kStage, "no station files");
  StationsScan out;
  ReadParams read;
  read.units = params.units;
  Cloud& merged = out.data.cloud;
  std::vector<Cloud> parts;
  std::size_t station_base = 0;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const StationFile& file = files[f];
    const std::string label = file.label.empty() ? file.path.string() : file.label;
    read.format = file.format;
    ScanData data = readScan(file.path, read);
    Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
    if (file.transform) {
      transform = rigidTransform(*file.transform, unitScaleMm(params.units.value_or(data.units)),
                                 "station file " + std::to_string(f + 1) + " (" + label + ")");
    }
    const std::size_t file_stations = std::max<std::size_t>(data.stations, 1);
    if (station_base + file_stations > std::numeric_limits<std::uint16_t>::max()) {
      throw Error(kStage, "more than 65535 stations in one scan");
    }
    if (f == 0) {
      out.data.format = data.format;
      out.data.units = data.units;
      merged.origin_mm = transform * data.cloud.origin_mm;
    }
    // Moved into the merged frame in place; the parts are joined once all are read, so the
    // merged cloud is allocated once instead of growing (and copying) file by file.
    Cloud& c = parts.emplace_back(std::move(data.cloud));
    const Eigen::Matrix3f r = transform.linear().cast<float>();
    const Eigen::Vector3f shift = (transform * c.origin_mm - merged.origin_mm).cast<float>();
    std::vector<std::size_t> per_station(file_stations, 0);
    c.station.resize(c.size(), 0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      c.points[i] = r * c.points[i] + shift;
      const std::size_t s = c.station[i];
      ++per_station[s];
      c.station[i] = static_cast<std::uint16_t>(station_base + s);
    }
    for (std::size_t s = 0; s < file_stations; ++s) {
      StationReport report;
      report.index = station_base + s;
      report.file = f;
      report.label = label;
      report.station_in_file = s;
      report.points = per_station[s];
      report.transform = transform;
      if (data.station_origins_mm.size() == file_stations) {
        report.origin_mm = transform * data.station_origins_mm[s];
      }
      out.stations.push_back(report);
    }
    station_base += file_stations;
    out.data.header_points += data.header_points;
    out.data.dropped_nonfinite += data.dropped_nonfinite;
    for (const auto& w : data.warnings) {
      out.data.warnings.push_back(files.size() > 1 ? label + ": " + w : w);
    }
  }
  out.data.stations = station_base;
  std::size_t total = 0;
  for (const auto& part : parts) total += part.size();
  merged.points.reserve(total);
  if (station_base > 1) merged.station.reserve(total);
  for (auto& part : parts) {
    merged.points.insert(merged.points.end(), part.points.begin(), part.points.end());
    if (station_base > 1)
      merged.station.insert(merged.station.end(), part.station.begin(), part.station.end());
    part = Cloud{};
  }
  parts.clear();

  if (params.register_icp) {
    IcpParams icp_params = params.icp;
    // PTX and E57 stations know where their scanner stood: normals can face it (Icp.h).
    if (icp_params.viewpoints_mm.empty()) icp_params.viewpoints_mm = allOrigins(out.stations);
    IcpResult icp = registerStations(merged, icp_params);
    applyStationCorrections(merged, icp.corrections);
    for (std::size_t s = 0; s < out.stations.size() && s < icp.corrections.size(); ++s) {
      auto& origin = out.stations[s].origin_mm;
      if (origin) *origin = icp.corrections[s] * *origin;
    }
    for (std::size_t s = 0; s < out.stations.size() && s < icp.stations.size(); ++s) {
      out.stations[s].icp = icp.stations[s];
    }
    out.warnings.insert(out.warnings.end(), icp.warnings.begin(), icp.warnings.end());
    out.registration = std::move(icp);
  }
  out.data.station_origins_mm = allOrigins(out.stations);
  out.data.warnings.insert(out.data.warnings.end(), out.warnings.begin(), out.warnings.end());
  out.elapsed_ms = stopwatch.elapsedMs();
  out.data.elapsed_ms = out.elapsed_ms;
  return out;
}

}  // namespace towerscan::engine
