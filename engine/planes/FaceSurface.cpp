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
  for (const auto k : use) {
    const Eigen::Vector3d d = pts[k].cast<double>() - centre;
    const Eigen::Matrix<double, 6, 1> t = s.terms(d), wt = weight[k] * t;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j <= i; ++j) a(i, j) += wt(i) * t(j);
    b += d.dot(normal) * wt;
  }
  // The warp terms only where they leave the slopes nearly as certain as a plane's (a face
  // seen all round); on a strip or a corner they would extrapolate the slopes.
  const Eigen::Matrix<double, 6, 6> full = a.selfadjointView<Eigen::Lower>();
  const Eigen::Matrix3d plane = full.topLeftCorner<3, 3>();
  const Eigen::Matrix3d plane_cov = plane.inverse();
  const Eigen::Matrix<double, 6, 6> cov = full.inverse();
  constexpr double kMaxInflation = 4.0;
  const bool warp = cov.allFinite() && cov(1, 1) <= kMaxInflation * plane_cov(1, 1) &&
                    cov(2, 2) <= kMaxInflation * plane_cov(2, 2);
  if (warp) {
    s.q = full.ldlt().solve(b);
  } else {
    s.q.head<3>() = plane.ldlt().solve(b.head<3>());
  }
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
