// The face plane of a warped end face sampled unevenly (engine/planes/FaceSurface.cpp,
// fitFaceSurface): a station near one side makes that side several times denser.
#include "engine/planes/EndFaces.h"

#include <gtest/gtest.h>

#include <random>

namespace towerscan::engine {
namespace {

constexpr double kL = 12600.0, kW = 8400.0, kH = 6000.0, kT = 60.0;

// A one-cell box (outer section kL × kW, kT plates, z from 0 to kH) with 1 mm noise; the
// upper face carries a propeller warp z = kH + warp · (2x / kL) · (2y / kW) and both faces are
// dense_factor times denser on their +y half. Its end planes are z = 0 and z = kH.
Cloud warpedBox(double warp_mm, double dense_factor, std::uint64_t seed) {
  Cloud cloud;
  cloud.origin_mm = Eigen::Vector3d(3.0e6, 1.0e6, 2.0e4);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Uniform points on the axis-aligned rectangle from lo to hi (one coordinate equal in both),
  // a horizontal one warped.
  const auto patch = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double per_m2,
                         double warp) {
    const Eigen::Vector3d size = hi - lo, a = size.cwiseAbs();
    const double area_m2 = 1e-6 * (a.x() * a.y() + a.y() * a.z() + a.z() * a.x());
    for (auto n = static_cast<std::size_t>(area_m2 * per_m2); n > 0; --n) {
      Eigen::Vector3d p = lo + size.cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
      p.z() += warp * (2.0 * p.x() / kL) * (2.0 * p.y() / kW);
      p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      cloud.points.push_back(cloud.local(cloud.origin_mm + p));
    }
  };
  const double x0 = kL / 2, y0 = kW / 2, xi = x0 - kT, yi = y0 - kT;
  constexpr double wall = 400.0, face = 3000.0;
  for (const double s : {-1.0, 1.0}) {
    patch({s * x0, -y0, 0.0}, {s * x0, y0, kH}, wall, 0.0);  // outer and inner plate sides
    patch({s * xi, -yi, 0.0}, {s * xi, yi, kH}, wall, 0.0);
    patch({-x0, s * y0, 0.0}, {x0, s * y0, kH}, wall, 0.0);
    patch({-xi, s * yi, 0.0}, {xi, s * yi, kH}, wall, 0.0);
  }
  for (const double z : {0.0, kH}) {
    const double warp = z > 0.0 ? warp_mm : 0.0;
    // Each half of the plate ring; the +y half dense_factor times denser.
    for (const double s : {-1.0, 1.0}) {
      const double per = s > 0.0 ? face * dense_factor : face;
      patch({-x0, s * yi, z}, {x0, s * y0, z}, per, warp);
      patch({xi, 0.0, z}, {x0, s * yi, z}, per, warp);
      patch({-x0, 0.0, z}, {-xi, s * yi, z}, per, warp);
    }
  }
  return cloud;
}

double microradians(const Eigen::Vector3d& n) {
  return 1e6 * n.normalized().cross(Eigen::Vector3d::UnitZ()).norm();
}

// A 0.5 mm twist with one half of each face six times denser: a plane alone fitted to the
// points tilts by about 4 · 0.5 / (kL · kW) × the points' mean y (44 µrad); the face's end
// plane is wanted (the erection stacks it), within the 1 mm noise (here 0.5–5 µrad).
TEST(EndFacesWarp, TwistedFaceSampledUnevenlyKeepsItsEndPlane) {
  for (const std::uint64_t seed : {1u, 2u}) {
    const Cloud cloud = warpedBox(0.5, 6.0, seed);
    EndFaceParams params;
    params.threads = 2;
    const EndFacesResult r = extractEndFaces(cloud, params);
    ASSERT_TRUE(r.upper.has_value());
    ASSERT_TRUE(r.lower.has_value());
    EXPECT_LT(microradians(r.upper->plane.normal), 10.0) << "seed " << seed;
    EXPECT_LT(microradians(r.lower->plane.normal), 10.0) << "seed " << seed;
  }
}

// The same box without the warp: the even terms cost the flat faces nothing.
TEST(EndFacesWarp, FlatFacesSampledUnevenlyStayFlat) {
  const Cloud cloud = warpedBox(0.0, 6.0, 3);
  EndFaceParams params;
  params.threads = 2;
  const EndFacesResult r = extractEndFaces(cloud, params);
  ASSERT_TRUE(r.upper.has_value());
  ASSERT_TRUE(r.lower.has_value());
  EXPECT_LT(microradians(r.upper->plane.normal), 10.0);
  EXPECT_LT(microradians(r.lower->plane.normal), 10.0);
}

}  // namespace
}  // namespace towerscan::engine
