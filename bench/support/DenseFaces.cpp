#include "bench/support/DenseFaces.h"

#include "engine/corners/CornerTypes.h"

#include <algorithm>
#include <random>
#include <vector>

namespace towerscan::bench {

void densifyFace(engine::SynthScan& scan, std::size_t count, std::uint64_t seed, double ring_mm) {
  const auto& v = scan.face.outline_plan.vertices_mm;
  std::vector<double> cum{0.0};
  for (std::size_t i = 0; i < v.size(); ++i)
    cum.push_back(cum.back() + (v[(i + 1) % v.size()] - v[i]).norm());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> along(0.0, cum.back()), depth(0.0, ring_mm);
  std::normal_distribution<double> noise(0.0, 1.0);
  engine::Cloud& cloud = scan.cloud;
  cloud.points.reserve(cloud.points.size() + count);
  const Eigen::Vector3d n = scan.face.plane.normal.normalized();
  for (std::size_t k = 0; k < count; ++k) {
    const double s = along(rng);
    const auto e =
        static_cast<std::size_t>(std::upper_bound(cum.begin(), cum.end(), s) - cum.begin() - 1);
    const Eigen::Vector2d a = v[e], b = v[(e + 1) % v.size()];
    const Eigen::Vector2d t = (b - a).normalized();
    const Eigen::Vector2d inward(-t.y(), t.x());  // the outline runs counter-clockwise
    const Eigen::Vector2d q = a + (s - cum[e]) * t + depth(rng) * inward;
    const Eigen::Vector3d p =
        engine::liftToPlane(scan.face.frame, scan.face.plane, q) + noise(rng) * n;
    cloud.points.push_back(cloud.local(p));
  }
  if (!cloud.station.empty()) cloud.station.resize(cloud.points.size(), cloud.station.back());
}

void densifyPair(engine::SynthPair& pair, double share, std::uint64_t seed) {
  if (!(share > 0.0)) return;
  for (engine::SynthScan* scan : {&pair.upper, &pair.lower}) {
    // share of the final scan on the face: extra = share · n / (1 − share).
    const auto extra =
        static_cast<std::size_t>(share * static_cast<double>(scan->cloud.size()) / (1.0 - share));
    densifyFace(*scan, extra, seed + (scan == &pair.upper ? 11 : 12));
  }
}

}  // namespace towerscan::bench
