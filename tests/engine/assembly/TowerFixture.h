#pragma once
/// A hand-built tower with a known answer: segments of plane end faces (FaceFixture.h) with
/// chosen perpendicularity errors, stacked face on face in a world whose z is the design
/// vertical (the bottom's lower face level, its centroid at the origin), each segment then
/// scanned in a frame of its own. The world poses are the truth of the erection.

#include "engine/assembly/Erection.h"
#include "tests/engine/assembly/FaceFixture.h"

#include <Eigen/Geometry>

#include <functional>
#include <string>
#include <vector>

namespace towerscan::engine::fixture {

struct TowerSegmentDesign {
  Eigen::Vector2d lower_tilt = Eigen::Vector2d::Zero();  ///< DesignFace::tilt of each face
  Eigen::Vector2d upper_tilt = Eigen::Vector2d::Zero();
  double height_mm = 6000.0;
  /// The upper face's steel above its plane (shims or machining applied to it), mm.
  std::function<double(const Eigen::Vector2d&)> upper_height;
};

/// A segment with the given face tilts (DesignFace::tilt), 6 m high.
inline TowerSegmentDesign tilted(double lx, double ly, double ux, double uy) {
  TowerSegmentDesign d;
  d.lower_tilt = {lx, ly};
  d.upper_tilt = {ux, uy};
  return d;
}

struct FixtureTower {
  std::vector<ScanAnalysis> analyses;
  std::vector<ErectionSegment> segments;
  /// Design frame (lower face centroid at the origin, axis z) to world, per segment.
  std::vector<Eigen::Isometry3d> world;
};

inline Eigen::Isometry3d upperOf(double height_mm) {
  return Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, height_mm));
}

/// Builds the tower; `spacing_mm` sets the face sampling (coarser is cheaper).
inline FixtureTower buildTower(const std::vector<TowerSegmentDesign>& design,
                               double spacing_mm = 40.0) {
  FixtureTower t;
  t.analyses.reserve(design.size());
  const auto normal = [](const Eigen::Vector2d& tilt) {
    return Eigen::Vector3d(tilt.x(), tilt.y(), 1.0).normalized();
  };
  for (std::size_t k = 0; k < design.size(); ++k) {
    Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
    if (k == 0) {
      w.linear() =
          Eigen::Quaterniond::FromTwoVectors(normal(design[0].lower_tilt), Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
    } else {
      const Eigen::Isometry3d& below = t.world[k - 1];
      w.linear() =
          Eigen::Quaterniond::FromTwoVectors(normal(design[k].lower_tilt),
                                             below.linear() * normal(design[k - 1].upper_tilt))
              .toRotationMatrix();
      w.translation() = below * Eigen::Vector3d(0.0, 0.0, design[k - 1].height_mm);
    }
    t.world.push_back(w);

    const Eigen::Isometry3d to_scan =
        placement(37.0 * static_cast<double>(k) + 11.0, 0.3 * static_cast<double>(k % 3),
                  Eigen::Vector3d(2.0e6 + 1000.0 * static_cast<double>(k), -1.5e6, 4.0e4));
    DesignFace lower;
    lower.spacing_mm = spacing_mm;
    lower.tilt = design[k].lower_tilt;
    DesignFace upper = lower;
    upper.tilt = design[k].upper_tilt;
    if (design[k].upper_height) upper.height = design[k].upper_height;
    ScanAnalysis a;
    a.axis = to_scan.linear() * Eigen::Vector3d::UnitZ();
    a.lower = makeFace(lower, FaceSide::Lower, to_scan);
    a.upper = makeFace(upper, FaceSide::Upper, to_scan * upperOf(design[k].height_mm));
    t.analyses.push_back(std::move(a));
    ErectionSegment s;
    s.name = "segment-" + std::to_string(k + 1);
    s.order = static_cast<long>(k + 1);
    s.design_x = Eigen::Vector3d(to_scan.linear() * Eigen::Vector3d::UnitX());
    t.segments.push_back(s);
  }
  for (std::size_t k = 0; k < design.size(); ++k) t.segments[k].analysis = &t.analyses[k];
  return t;
}

}  // namespace towerscan::engine::fixture
