#pragma once
/// Hand-built end faces with known corners, shared by the corner tests.

#include "engine/core/Cloud.h"
#include "engine/corners/CornerTypes.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace towerscan::testing {

/// A face frame turned by `yaw_deg` about z, far from the scan origin.
inline engine::FaceFrame farFrame(double yaw_deg) {
  engine::FaceFrame frame;
  frame.origin_mm = {2.5e6, 1.1e6, 3e4};
  const double a = yaw_deg * M_PI / 180.0;
  frame.x_axis = {std::cos(a), std::sin(a), 0.0};
  frame.y_axis = {-std::sin(a), std::cos(a), 0.0};
  frame.z_axis = Eigen::Vector3d::UnitZ();
  return frame;
}

inline engine::Plane planeOf(const engine::FaceFrame& frame) {
  engine::Plane plane;
  plane.normal = frame.z_axis;
  plane.point_mm = frame.origin_mm;
  return plane;
}

/// Outer boundary of a length × width rectangle centred on the plan origin, its corners
/// cut by `chamfer_mm` legs, sampled every `step_mm`, with Gaussian noise `noise_mm`.
inline std::vector<Eigen::Vector2d> rectangleBoundary(double length, double width,
                                                      double chamfer_mm, double step_mm,
                                                      double noise_mm, std::uint64_t seed) {
  const double hx = length / 2.0;
  const double hy = width / 2.0;
  const double c = chamfer_mm;
  const std::vector<Eigen::Vector2d> poly = {{-hx + c, -hy}, {hx - c, -hy}, {hx, -hy + c},
                                             {hx, hy - c},   {hx - c, hy},  {-hx + c, hy},
                                             {-hx, hy - c},  {-hx, -hy + c}};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_mm);
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i];
    const Eigen::Vector2d b = poly[(i + 1) % poly.size()];
    const double len = (b - a).norm();
    if (len <= 0.0) continue;
    const int n = static_cast<int>(len / step_mm);
    for (int k = 0; k < n; ++k) {
      Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
      if (noise_mm > 0.0) p += Eigen::Vector2d(noise(rng), noise(rng));
      out.push_back(p);
    }
  }
  return out;
}

/// Side-wall points below a face (heights −10 … −400 mm) on the sharp rectangle's outer
/// surfaces, every `step_mm`, with noise and a share of uniform outliers.
inline engine::Cloud wallCloud(const engine::FaceFrame& frame, double length, double width,
                               double step_mm, double noise_mm, double outlier_share,
                               std::uint64_t seed) {
  engine::Cloud cloud;
  cloud.origin_mm = frame.origin_mm;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_mm);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double hx = length / 2.0;
  const double hy = width / 2.0;
  const auto add = [&](const Eigen::Vector2d& plan, double h) {
    Eigen::Vector3d p = frame.toScan(plan, h);
    p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    cloud.points.push_back(cloud.local(p));
  };
  for (double h = -10.0; h >= -400.0; h -= step_mm) {
    for (double x = -hx; x <= hx; x += step_mm) {
      add({x, -hy}, h);
      add({x, hy}, h);
    }
    for (double y = -hy; y <= hy; y += step_mm) {
      add({-hx, y}, h);
      add({hx, y}, h);
    }
  }
  const auto outliers = static_cast<std::size_t>(outlier_share * static_cast<double>(cloud.size()));
  for (std::size_t i = 0; i < outliers; ++i) {
    const Eigen::Vector2d plan((unit(rng) - 0.5) * (length + 200.0),
                               (unit(rng) - 0.5) * (width + 200.0));
    const Eigen::Vector3d p = frame.toScan(plan, -400.0 * unit(rng));
    cloud.points.push_back(cloud.local(p));
  }
  return cloud;
}

/// The sharp rectangle's true corners in plan, CornerName order.
inline std::array<Eigen::Vector2d, 4> rectangleCorners(double length, double width) {
  return {Eigen::Vector2d(-length / 2, -width / 2), Eigen::Vector2d(length / 2, -width / 2),
          Eigen::Vector2d(length / 2, width / 2), Eigen::Vector2d(-length / 2, width / 2)};
}

}  // namespace towerscan::testing
