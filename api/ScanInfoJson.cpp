#include "api/ScanInfoJson.h"

#include <cmath>

namespace towerscan::api {
namespace {

nlohmann::json vectorMm(const Eigen::Vector3d& v) {
  nlohmann::json out = nlohmann::json::array();
  for (int a = 0; a < 3; ++a) out.push_back(std::round(v[a] * 1000.0) / 1000.0);
  return out;
}

}  // namespace

nlohmann::json scanInfoJson(const engine::ScanData& data) {
  const engine::Bounds bounds = engine::boundsOf(data.cloud);
  return {
      {"format", std::string(engine::formatName(data.format))},
      {"points", data.cloud.size()},
      {"bbox_mm", {{"min", vectorMm(bounds.min_mm)}, {"max", vectorMm(bounds.max_mm)}}},
      {"stations", data.stations},
      {"warnings", data.warnings},
      {"header_points", data.header_points},
      {"dropped_nonfinite", data.dropped_nonfinite},
      {"read_ms", data.elapsed_ms},
  };
}

}  // namespace towerscan::api
