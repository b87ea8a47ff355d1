// The outer walls' refit within the section and the segment axis from them; see WallRefit.h.
#include "engine/planes/WallRefit.h"

#include "engine/planes/EndFacesPoints.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace towerscan::engine::faces_detail {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The points an outer wall is refitted on: those within the section, i.e. inside every outer
// wall across it by the inlier distance (normals outward) and between the segment's ends
// (`ends`, along `axis_f`, when known) by band_mm. Its inlier slab also holds clutter in line with
// it past a corner (a few per cent of its points tilt it by tenths of a milliradian), the strip of
// the wall across at the corner, and each end face's outer strip and rim pixels, inward of it at
// one end (on a densely scanned face a third of the slab): none of them the wall. All of its
// points when under three are left.
std::vector<std::uint32_t> withinSection(const Cloud& cloud, const std::vector<Plane>& found,
                                         std::size_t w, const std::vector<std::uint32_t>& inliers,
                                         const Eigen::Vector3f& axis_f,
                                         const std::optional<std::pair<double, double>>& ends,
                                         const EndFaceParams& params) {
  const double lo = ends ? ends->first + params.band_mm : -1e300;
  const double hi = ends ? ends->second - params.band_mm : 1e300;
  std::vector<std::pair<Eigen::Vector3d, double>> across;  // inside: n · p + d ≤ 0, local frame
  for (const auto& pl : found)
    if (std::abs(pl.normal.dot(found[w].normal)) < std::cos(45.0 * kDeg))
      across.emplace_back(pl.normal, params.planes.distance_threshold_mm -
                                         pl.normal.dot(pl.point_mm - cloud.origin_mm));
  std::vector<std::uint32_t> out;
  for (const auto i : inliers) {
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    const auto h = static_cast<double>(axis_f.dot(cloud.points[i]));
    if (h > lo && h < hi && std::all_of(across.begin(), across.end(), [&](const auto& a) {
          return a.first.dot(p) + a.second <= 0.0;
        }))
      out.push_back(i);
  }
  return out.size() >= 3 ? out : inliers;
}

// A wall's plane from its points, refitted on those within reject_k × rms of it (what is left
// of the above near the wall, and stray points in its slab).
Plane refitWall(const Cloud& cloud, const std::vector<std::uint32_t>& points,
                const EndFaceParams& params) {
  Plane plane = fitPlanePca(cloud, points);
  std::vector<std::uint32_t> use = points;
  for (int round = 0; round < 5; ++round) {
    const double cut = params.reject_k * plane.rms_mm;
    std::vector<std::uint32_t> next;
    for (const auto i : points)
      if (std::abs(plane.signedDistance(cloud.world(i))) <= cut) next.push_back(i);
    if (next.size() < 3 || next == use) break;
    use = std::move(next);
    plane = fitPlanePca(cloud, use);
  }
  return plane;
}

}  // namespace

std::vector<Plane> planesOf(const std::vector<DetectedPlane>& walls) {
  std::vector<Plane> out;
  for (const auto& w : walls) out.push_back(w.plane);
  return out;
}

std::vector<float> wallHeights(const Cloud& cloud, const std::vector<DetectedPlane>& walls,
                               const Eigen::Vector3f& axis_f) {
  std::size_t total = 0;
  for (const auto& w : walls) total += w.inliers.size();
  std::vector<float> h;
  reserveHuge(h, total);
  for (const auto& w : walls)
    for (const auto i : w.inliers) h.push_back(axis_f.dot(cloud.points[i]));
  return h;
}

void refitWalls(const Cloud& cloud, std::vector<DetectedPlane>& walls,
                const std::vector<Plane>& found, const Eigen::Vector3f& axis_f,
                const std::optional<std::pair<double, double>>& ends, const EndFaceParams& params) {
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const std::vector<std::uint32_t> in =
        withinSection(cloud, found, w, walls[w].inliers, axis_f, ends, params);
    walls[w].plane = refitWall(cloud, thinEvenly(in, params.max_fit_points), params);
    if (walls[w].plane.normal.dot(found[w].normal) < 0.0)
      walls[w].plane.normal = -walls[w].plane.normal;
  }
}

Eigen::Vector3d axisOfWalls(const std::vector<DetectedPlane>& walls, const Eigen::Vector3d& axis) {
  bool crossed = false;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& a : walls) {
    const Eigen::Vector3d& n = a.plane.normal;
    scatter += static_cast<double>(a.plane.inliers) * n * n.transpose();
    for (const auto& b : walls) crossed = crossed || n.cross(b.plane.normal).norm() > 0.7;
  }
  if (!crossed) return axis;
  const Eigen::Vector3d a =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0).normalized();
  return a.dot(axis) < 0.0 ? Eigen::Vector3d(-a) : a;
}

}  // namespace towerscan::engine::faces_detail
