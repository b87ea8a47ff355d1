// The end-face plane's warp; see FaceSurface.h.
#include "engine/planes/FaceSurface.h"

#include "engine/core/Statistics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace towerscan::engine::faces_detail {

FaceSurface fitFaceSurface(const std::vector<LocalPoint>& pts, const std::vector<double>& weight,
                           const std::vector<std::size_t>& use, const Eigen::Vector3d& normal,
                           const Eigen::Vector3d& centre) {
  FaceSurface s;
  s.centre = centre;
  s.normal = normal;
  s.eu = normal.unitOrthogonal();
  s.ev = normal.cross(s.eu);
  // The lower triangle only, the outer products being symmetric.
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  double zz = 0.0;
  for (const auto k : use) {
    const Eigen::Vector3d d = pts[k].cast<double>() - centre;
    const Eigen::Matrix<double, 6, 1> t = s.terms(d), wt = weight[k] * t;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j <= i; ++j) a(i, j) += wt(i) * t(j);
    b += d.dot(normal) * wt;
    zz += weight[k] * d.dot(normal) * d.dot(normal);
  }
  // The warp terms only where they leave the slopes nearly as certain as a plane's (a face
  // seen all round); on a strip or a corner they would extrapolate the slopes.
  const Eigen::Matrix<double, 6, 6> full = a.selfadjointView<Eigen::Lower>();
  const Eigen::Matrix3d plane = full.topLeftCorner<3, 3>();
  const Eigen::Matrix3d plane_cov = plane.inverse();
  const Eigen::Matrix<double, 6, 6> cov = full.inverse();
  constexpr double kMaxInflation = 4.0;
  // F(3, n) beyond this happens by chance about once in a thousand fits.
  constexpr double kWarpF = 5.5;
  const bool certain = cov.allFinite() && cov(1, 1) <= kMaxInflation * plane_cov(1, 1) &&
                       cov(2, 2) <= kMaxInflation * plane_cov(2, 2);
  const Eigen::Vector3d flat = plane.ldlt().solve(b.head<3>());
  s.q.head<3>() = flat;
  if (!certain || use.size() <= 12) return s;
  // Only a warp the points show: on a sparse face its terms would add their noise to the
  // slopes, so the fit keeps them when they lower the residual beyond chance (an F test).
  const Eigen::Matrix<double, 6, 1> warped = full.ldlt().solve(b);
  const double rss_flat = zz - flat.dot(b.head<3>()), rss_warped = zz - warped.dot(b);
  const double dof = static_cast<double>(use.size() - 6);
  if (rss_warped > 0.0 && (rss_flat - rss_warped) / 3.0 > kWarpF * rss_warped / dof) s.q = warped;
  return s;
}

Eigen::Vector3d extentCentre(const std::vector<LocalPoint>& pts,
                             const std::vector<std::size_t>& use, const Eigen::Vector3d& normal) {
  const Eigen::Vector3d eu = normal.unitOrthogonal(), ev = normal.cross(eu);
  std::vector<float> us, vs;
  us.reserve(use.size());
  vs.reserve(use.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto k : use) {
    const Eigen::Vector3d p = pts[k].cast<double>();
    us.push_back(static_cast<float>(p.dot(eu)));
    vs.push_back(static_cast<float>(p.dot(ev)));
    mean += p;
  }
  mean /= static_cast<double>(use.size());
  const double uc = 0.5 * (quantile(us, 0.001) + quantile(us, 0.999));
  const double vc = 0.5 * (quantile(vs, 0.001) + quantile(vs, 0.999));
  return mean + (uc - mean.dot(eu)) * eu + (vc - mean.dot(ev)) * ev;
}

}  // namespace towerscan::engine::faces_detail
