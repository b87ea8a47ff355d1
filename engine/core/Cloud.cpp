#include "engine/core/Cloud.h"

#include <limits>

namespace towerscan::engine {

Bounds boundsOf(const Cloud& cloud) {
  if (cloud.empty()) return {};
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  for (const auto& p : cloud.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {cloud.world(lo), cloud.world(hi)};
}

Cloud selectPoints(const Cloud& cloud, const std::vector<std::uint32_t>& indices) {
  Cloud out;
  out.origin_mm = cloud.origin_mm;
  out.points.reserve(indices.size());
  for (auto i : indices) out.points.push_back(cloud.points[i]);
  if (!cloud.station.empty()) {
    out.station.reserve(indices.size());
    for (auto i : indices) out.station.push_back(cloud.station[i]);
  }
  return out;
}

}  // namespace towerscan::engine
