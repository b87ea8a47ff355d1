#include "service/StationsJson.h"

namespace towerscan::service {
namespace {

using nlohmann::json;

json matrixJson(const Eigen::Isometry3d& t) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) {
    json row = json::array();
    for (int c = 0; c < 4; ++c) row.push_back(t.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

json stationsJson(const engine::StationsScan& scan) {
  json out = json::array();
  for (const auto& s : scan.stations) {
    json entry = {{"index", s.index},         {"file", s.label},
                  {"file_index", s.file},     {"station_in_file", s.station_in_file},
                  {"points", s.points},       {"transform", matrixJson(s.transform)},
                  {"origin_mm", nullptr},     {"icp", nullptr},
                  {"warnings", json::array()}};
    if (s.origin_mm) entry["origin_mm"] = {s.origin_mm->x(), s.origin_mm->y(), s.origin_mm->z()};
    if (s.icp) {
      const auto& icp = *s.icp;
      entry["icp"] = {{"anchor", icp.anchor},
                      {"applied", icp.applied},
                      {"converged", icp.converged},
                      {"iterations", icp.iterations},
                      {"samples", icp.samples},
                      {"correspondences", icp.correspondences},
                      {"fitness", icp.fitness},
                      {"rmse_mm", icp.rmse_mm},
                      {"correction_mm", icp.correction_mm},
                      {"correction_deg", icp.correction_deg},
                      {"correction", matrixJson(icp.correction)}};
      entry["warnings"] = icp.warnings;
    }
    out.push_back(entry);
  }
  return out;
}

}  // namespace towerscan::service
