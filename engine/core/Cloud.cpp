#include "engine/core/Cloud.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <limits>

namespace towerscan::engine {
namespace {

template <typename T>
void releaseSpare(std::vector<T>& v) {
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto used = reinterpret_cast<std::uintptr_t>(v.data() + v.size());
  const auto end = reinterpret_cast<std::uintptr_t>(v.data() + v.capacity());
  const std::uintptr_t first = (used + page - 1) / page * page;
  const std::uintptr_t last = end / page * page;
  // The pages stay mapped and read as zeros: a later push_back may use them again.
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

}  // namespace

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

void releaseSpareCapacity(Cloud& cloud) {
  releaseSpare(cloud.points);
  releaseSpare(cloud.station);
}

}  // namespace towerscan::engine
