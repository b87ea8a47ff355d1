#include "engine/core/CloudMotion.h"

namespace towerscan::engine {

Cloud moved(const Cloud& cloud, const Eigen::Isometry3d& motion) {
  Cloud out;
  out.origin_mm = motion * cloud.origin_mm;
  out.station = cloud.station;
  const Eigen::Matrix3f r = motion.linear().cast<float>();
  out.points.reserve(cloud.size());
  for (const auto& p : cloud.points) out.points.push_back(r * p);
  return out;
}

}  // namespace towerscan::engine
