#include "engine/synth/SegmentSynth.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include <cmath>
#include <optional>

namespace towerscan::engine {
namespace {

SynthParams smallParams(std::size_t points = 60'000) {
  SynthParams p;
  p.points = points;
  p.seed = 7;
  p.labels = true;
  return p;
}

/// Least-squares plane through `points` (PCA).
Plane fitPlane(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& q : points) mean += q;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& q : points) scatter += (q - mean) * (q - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  Plane plane;
  plane.normal = solver.eigenvectors().col(0);
  plane.point_mm = mean;
  plane.inliers = points.size();
  return plane;
}

Eigen::Vector3d intersect(const Plane& a, const Plane& b, const Plane& c) {
  Eigen::Matrix3d m;
  m.row(0) = a.normal.transpose();
  m.row(1) = b.normal.transpose();
  m.row(2) = c.normal.transpose();
  const Eigen::Vector3d rhs(a.normal.dot(a.point_mm), b.normal.dot(b.point_mm),
                            c.normal.dot(c.point_mm));
  return m.colPivHouseholderQr().solve(rhs);
}

/// The truth check of issue 2 §5: fit the four outer side walls in a band next to the
/// end face and the face itself, intersect, and return the four corners (by CornerName).
std::array<Eigen::Vector3d, 4> cornersFromWalls(const SynthScan& scan, double chamfer_mm) {
  const FaceTruth& truth = scan.face;
  const FaceFrame& frame = truth.frame;
  const double inward = truth.side == FaceSide::Upper ? -1.0 : 1.0;  // into the segment
  std::array<std::vector<Eigen::Vector3d>, 4> walls;
  std::vector<Eigen::Vector3d> face;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const Eigen::Vector3d q = scan.cloud.world(i);
    const double h = inward * frame.height(q);
    if (scan.labels[i] == SynthSurface::EndFace && std::abs(h) < 50.0) face.push_back(q);
    if (scan.labels[i] != SynthSurface::OuterWall || h < 50.0 || h > 800.0) continue;
    const Eigen::Vector2d plan = frame.toPlan(q);
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = truth.corners_plan_mm[k];
      const Eigen::Vector2d b = truth.corners_plan_mm[(k + 1) % 4];
      const Eigen::Vector2d u = (b - a).normalized();
      const double along = (plan - a).dot(u);
      const double off = std::abs((plan - a).x() * u.y() - (plan - a).y() * u.x());
      if (off < 20.0 && along > chamfer_mm + 200.0 && along < (b - a).norm() - chamfer_mm - 200.0) {
        walls[k].push_back(q);
      }
    }
  }
  const Plane face_plane = fitPlane(face);
  std::array<Plane, 4> planes;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_GT(walls[k].size(), 150U) << "side " << k;
    planes[k] = fitPlane(walls[k]);
  }
  std::array<Eigen::Vector3d, 4> corners;
  for (std::size_t k = 0; k < 4; ++k)
    corners[k] = intersect(planes[(k + 3) % 4], planes[k], face_plane);
  return corners;
}

void expectTruthMatchesWalls(const SynthParams& p, double tolerance_mm) {
  const SynthPair pair = synthesizePair(p);
  for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
    const auto fitted = cornersFromWalls(*scan, p.chamfer_mm);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_LT((fitted[k] - scan->face.corners_mm[k]).norm(), tolerance_mm)
          << (scan == &pair.upper ? "upper " : "lower ") << cornerLabel(kCornerNames[k])
          << " fitted " << fitted[k].transpose() << " truth "
          << scan->face.corners_mm[k].transpose();
    }
  }
}

TEST(SegmentSynth, SameSeedSameScansAndTruth) {
  const SynthParams p = smallParams();
  const SynthPair a = synthesizePair(p);
  const SynthPair b = synthesizePair(p);
  ASSERT_EQ(a.upper.cloud.size(), b.upper.cloud.size());
  ASSERT_EQ(a.lower.cloud.size(), b.lower.cloud.size());
  EXPECT_EQ(a.upper.cloud.origin_mm, b.upper.cloud.origin_mm);
  EXPECT_TRUE(a.upper.cloud.points == b.upper.cloud.points);
  EXPECT_TRUE(a.lower.cloud.points == b.lower.cloud.points);
  EXPECT_TRUE(a.lower.cloud.station == b.lower.cloud.station);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(a.upper.face.corners_mm[k], b.upper.face.corners_mm[k]);
    EXPECT_EQ(a.lower.face.corners_mm[k], b.lower.face.corners_mm[k]);
    EXPECT_EQ(a.errors[k].error_mm, b.errors[k].error_mm);
  }
}

TEST(SegmentSynth, OutputDoesNotDependOnThreadCount) {
  SynthParams p = smallParams();
  p.threads = 1;
  const SynthPair one = synthesizePair(p);
  p.threads = 3;
  const SynthPair three = synthesizePair(p);
  EXPECT_TRUE(one.upper.cloud.points == three.upper.cloud.points);
  EXPECT_TRUE(one.lower.cloud.points == three.lower.cloud.points);
  EXPECT_TRUE(one.lower.labels == three.lower.labels);
}

TEST(SegmentSynth, DifferentSeedDifferentScansAndTruth) {
  SynthParams p = smallParams();
  const SynthPair a = synthesizePair(p);
  p.seed = 8;
  const SynthPair b = synthesizePair(p);
  EXPECT_FALSE(a.upper.cloud.points == b.upper.cloud.points);
  EXPECT_NE(a.lower.face.corners_mm[0], b.lower.face.corners_mm[0]);
  EXPECT_NE(a.errors[0].error_mm, b.errors[0].error_mm);
}

TEST(SegmentSynth, PointCountIsCloseToRequested) {
  for (const std::size_t points : {20'000UL, 150'000UL}) {
    SynthParams p = smallParams(points);
    const SynthPair pair = synthesizePair(p);
    for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
      const double n = static_cast<double>(scan->cloud.size());
      EXPECT_NEAR(n, static_cast<double>(points), 0.03 * static_cast<double>(points));
      std::size_t by_surface = 0;
      for (auto count : scan->points_by_surface) by_surface += count;
      EXPECT_EQ(by_surface, scan->cloud.size());
      EXPECT_EQ(scan->points_by_surface[static_cast<std::size_t>(SynthSurface::Outlier)],
                static_cast<std::size_t>(std::llround(0.06 * static_cast<double>(points))));
    }
  }
}

TEST(SegmentSynth, WallsFittedNearTheFaceMeetAtTheTruthCorners) {
  SynthParams p = smallParams(300'000);
  p.noise_mm = 0.0;
  p.outlier_fraction = 0.0;
  expectTruthMatchesWalls(p, 0.1);
}

TEST(SegmentSynth, ChamferedTurnedTiltedFarAwayAndNoisyStillMatchesTruth) {
  SynthParams p = smallParams(300'000);
  p.chamfer_mm = 400.0;
  p.yaw_deg = 33.0;
  p.tilt_deg = 4.0;
  p.offset_mm = Eigen::Vector3d(2.5e6, 1.1e6, 3e4);
  p.noise_mm = 0.3;
  p.outlier_fraction = 0.0;
  expectTruthMatchesWalls(p, 0.1);
}

TEST(SegmentSynth, CornerErrorsAreLowerMinusUpperWithinTheRange) {
  const SynthPair pair = synthesizePair(smallParams());
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& e = pair.errors[k];
    EXPECT_EQ(e.corner, kCornerNames[k]);
    const Eigen::Vector3d delta = pair.lower.face.corners_mm[k] - pair.upper.face.corners_mm[k];
    EXPECT_LT((e.delta_mm - delta).norm(), 1e-9);
    EXPECT_NEAR(e.error_mm, delta.norm(), 1e-9);
    EXPECT_NEAR(e.delta_plan_mm.norm(), e.error_mm, 1e-9);
    EXPECT_GE(e.error_mm, 5.0);
    EXPECT_LE(e.error_mm, 60.0);
  }
  EXPECT_GE(pair.max_error_mm, pair.min_error_mm);
}

TEST(SegmentSynth, PerfectPairHasOnlyTheUpperDeviations) {
  SynthParams p = smallParams();
  p.upper_deviation_mm = 0.0;
  p.next_min_error_mm = 0.0;
  p.next_max_error_mm = 0.0;
  const SynthPair pair = synthesizePair(p);
  EXPECT_LT(pair.max_error_mm, 1e-9);
  EXPECT_NEAR(pair.upper.face.length_mm, p.length_mm, 1e-9);
  EXPECT_NEAR(pair.upper.face.width_mm, p.width_mm, 1e-9);
}

TEST(SegmentSynth, CornersAreNamedInAPlanFrameWhoseXPointsAlongScanX) {
  for (const double yaw : {0.0, 100.0, 180.0, -135.0}) {
    SynthParams p = smallParams(20'000);
    p.yaw_deg = yaw;
    const SynthPair pair = synthesizePair(p);
    for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
      const FaceTruth& f = scan->face;
      EXPECT_GT(f.frame.x_axis.x(), 0.0) << "yaw " << yaw;
      EXPECT_NEAR(f.frame.z_axis.dot(f.frame.x_axis.cross(f.frame.y_axis)), 1.0, 1e-12);
      EXPECT_GT(f.frame.z_axis.z(), 0.99);
      const auto& c = f.corners_plan_mm;
      EXPECT_LT(c[0].x(), 0.0);  // bottom_left
      EXPECT_LT(c[0].y(), 0.0);
      EXPECT_GT(c[1].x(), 0.0);  // bottom_right
      EXPECT_LT(c[1].y(), 0.0);
      EXPECT_GT(c[2].x(), 0.0);  // top_right
      EXPECT_GT(c[2].y(), 0.0);
      EXPECT_LT(c[3].x(), 0.0);  // top_left
      EXPECT_GT(c[3].y(), 0.0);
      EXPECT_NEAR(f.length_mm, p.length_mm, 100.0);
      EXPECT_NEAR(f.width_mm, p.width_mm, 100.0);
    }
    // Same names on both faces: corresponding corners are close.
    EXPECT_LE(pair.max_error_mm, 60.0);
  }
}

TEST(SegmentSynth, OutlineIsCounterClockwiseAndChamfered) {
  SynthParams p = smallParams(20'000);
  p.chamfer_mm = 300.0;
  p.upper_deviation_mm = 0.0;
  const SynthPair pair = synthesizePair(p);
  const Ring& ring = pair.upper.face.outline_plan;
  ASSERT_EQ(ring.vertices_mm.size(), 8U);
  EXPECT_NEAR(signedArea(ring), p.length_mm * p.width_mm - 2.0 * p.chamfer_mm * p.chamfer_mm, 1e-3);
  EXPECT_EQ(pair.upper.face.outline_mm.size(), 8U);
  // The truth corner is the meeting point of the sides, outside the chamfered steel.
  const Eigen::Vector2d corner = pair.upper.face.corners_plan_mm[0];
  for (const auto& v : ring.vertices_mm) EXPECT_GT((v - corner).norm(), p.chamfer_mm - 1e-6);
}

TEST(SegmentSynth, EndFaceIsASteelRingWithABlindZoneOverTheSupports) {
  SynthParams p = smallParams(300'000);
  p.noise_mm = 0.0;
  const SynthPair pair = synthesizePair(p);
  auto facePlan = [](const SynthScan& scan) {
    std::vector<Eigen::Vector2d> out;
    for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
      if (scan.labels[i] != SynthSurface::EndFace) continue;
      const Eigen::Vector3d q = scan.cloud.world(i);
      if (std::abs(scan.face.frame.height(q)) < 50.0) out.push_back(scan.face.frame.toPlan(q));
    }
    return out;
  };
  const auto upper = facePlan(pair.upper);
  const auto lower = facePlan(pair.lower);
  ASSERT_GT(upper.size(), 1000U);
  ASSERT_GT(lower.size(), 300U);
  // Nothing in the middle of a cell: the face is the steel, not a rectangle.
  for (const auto& q : upper)
    EXPECT_FALSE(std::abs(q.x() + 4200.0) < 1000.0 && std::abs(q.y()) < 2000.0);
  // The supports' tops rest on the lower face near its corners: no points there;
  // the upper face of N has them.
  // Points of the plate ring 150–500 mm from a corner along its side (the supports cover 650 mm).
  auto nearCorner = [](const std::vector<Eigen::Vector2d>& pts, const FaceTruth& face,
                       std::size_t k, double from = 150.0, double to = 500.0) {
    const Eigen::Vector2d corner = face.corners_plan_mm[k];
    const Eigen::Vector2d u = (face.corners_plan_mm[(k + 1) % 4] - corner).normalized();
    const Eigen::Vector2d inward(-u.y(), u.x());
    std::size_t n = 0;
    for (const auto& q : pts) {
      const double along = (q - corner).dot(u);
      const double across = (q - corner).dot(inward);
      n += along > from && along < to && across > -5.0 && across < 70.0 ? 1 : 0;
    }
    return n;
  };
  std::size_t beyond = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(nearCorner(lower, pair.lower.face, k), 0U) << cornerLabel(kCornerNames[k]);
    EXPECT_GT(nearCorner(upper, pair.upper.face, k), 0U) << cornerLabel(kCornerNames[k]);
    beyond += nearCorner(lower, pair.lower.face, k, 1500.0, 3000.0);
  }
  EXPECT_GT(beyond, 0U);  // the ring beyond the supports is seen
}

TEST(SegmentSynth, PtxStationsHoldEveryPointInTheirOwnFrame) {
  SynthParams p = smallParams(20'000);
  p.stations = 3;
  p.offset_mm = Eigen::Vector3d(2.5e6, 1.1e6, 3e4);
  p.yaw_deg = 20.0;
  const SynthPair pair = synthesizePair(p);
  const auto stations = ptxStations(pair.upper);
  ASSERT_EQ(stations.size(), 3U);
  std::size_t total = 0;
  for (std::size_t s = 0; s < stations.size(); ++s) {
    total += stations[s].cloud.size();
    EXPECT_EQ(stations[s].cloud.size(), pair.upper.stations[s].points);
    // Station-local coordinates stay within the scene, far from the 2.5e6 mm offset.
    EXPECT_LT(boundsOf(stations[s].cloud).extent_mm().norm(), 6e4);
  }
  EXPECT_EQ(total, pair.upper.cloud.size());
  // The first point of station 0, mapped back, is a point of the scan.
  std::optional<std::size_t> first;
  for (std::size_t i = 0; i < pair.upper.cloud.size() && !first; ++i) {
    if (pair.upper.cloud.station[i] == 0) first = i;
  }
  ASSERT_TRUE(first.has_value());
  const Eigen::Vector3d back =
      stations[0].station_to_common * stations[0].cloud.world(std::size_t{0});
  EXPECT_LT((back - pair.upper.cloud.world(*first)).norm(), 0.01);
}

TEST(SegmentSynth, RegistrationErrorMovesEachStationRigidlyWithinItsBound) {
  SynthParams p = smallParams();
  p.noise_mm = 0.0;
  const SynthPair exact = synthesizePair(p);
  p.registration_mm = 3.0;
  const SynthPair moved = synthesizePair(p);
  const Cloud& a = exact.lower.cloud;
  const Cloud& b = moved.lower.cloud;
  ASSERT_EQ(a.size(), b.size());
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (moved.lower.labels[i] == SynthSurface::Outlier) continue;
    const Eigen::Vector3d station = moved.lower.stations[b.station[i]].position_mm;
    const double range_m = (a.world(i) - station).norm() / 1000.0;
    const double shift = (b.world(i) - a.world(i)).norm();
    EXPECT_LE(shift, 3.0 * (1.0 + range_m / 10.0) + 1e-3);
    largest = std::max(largest, shift);
  }
  EXPECT_GT(largest, 1.0);
  // The truth is the sampled geometry, not the misregistered points.
  EXPECT_EQ(exact.lower.face.corners_mm[0], moved.lower.face.corners_mm[0]);
}

TEST(SegmentSynth, HandheldFactorThickensOnlyTheLowerFaceOfNext) {
  SynthParams p = smallParams();
  p.handheld_factor = 1.0;
  const SynthPair stations_only = synthesizePair(p);
  p.handheld_factor = 8.0;
  const SynthPair with_handheld = synthesizePair(p);
  const auto face = static_cast<std::size_t>(SynthSurface::EndFace);
  const double ratio =
      static_cast<double>(with_handheld.lower.points_by_surface[face]) /
      static_cast<double>(std::max<std::size_t>(1, stations_only.lower.points_by_surface[face]));
  EXPECT_GT(ratio, 5.0);
  EXPECT_LT(ratio, 9.0);
  EXPECT_TRUE(stations_only.upper.cloud.points == with_handheld.upper.cloud.points);
}

TEST(SegmentSynth, BothFacesPutsBothEndFacesInEachScan) {
  SynthParams p = smallParams(150'000);
  p.stations = 3;
  auto endFacePoints = [](const SynthScan& scan, double height_mm) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
      const double h = scan.face.frame.height(scan.cloud.world(i));
      n += scan.labels[i] == SynthSurface::EndFace && std::abs(h - height_mm) < 50.0 ? 1 : 0;
    }
    return n;
  };
  const SynthPair split = synthesizePair(p);
  EXPECT_EQ(endFacePoints(split.upper, -p.height_mm), 0U);  // N's lower face: no low station
  EXPECT_EQ(endFacePoints(split.lower, p.height_mm), 0U);   // N+1's upper face: none elevated
  p.both_faces = true;
  const SynthPair whole = synthesizePair(p);
  ASSERT_EQ(whole.upper.stations.size(), 6U);
  EXPECT_TRUE(whole.upper.stations[0].elevated);
  EXPECT_FALSE(whole.upper.stations[5].elevated);
  EXPECT_GT(endFacePoints(whole.upper, 0.0), 100U);
  EXPECT_GT(endFacePoints(whole.upper, -p.height_mm), 100U);
  EXPECT_GT(endFacePoints(whole.lower, 0.0), 100U);
  EXPECT_GT(endFacePoints(whole.lower, p.height_mm), 100U);
}

TEST(SegmentSynth, ChamberWallOffsetMovesTheWallsAlongX) {
  // End-face steel in the middle of the width, where only the chamber walls stand.
  auto wallPoints = [](const SynthScan& scan, double x_mm) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
      if (scan.labels[i] != SynthSurface::EndFace) continue;
      const Eigen::Vector3d q = scan.cloud.world(i);
      if (std::abs(scan.face.frame.height(q)) > 50.0) continue;
      const Eigen::Vector2d plan = scan.face.frame.toPlan(q);
      n += std::abs(plan.x() - x_mm) < 30.0 && std::abs(plan.y()) < 3000.0 ? 1 : 0;
    }
    return n;
  };
  SynthParams p = smallParams(300'000);
  p.noise_mm = 0.0;
  const SynthPair even = synthesizePair(p);
  p.chamber_wall_offset_mm = 300.0;
  const SynthPair moved = synthesizePair(p);
  // Three cells of 4200 mm: walls at x = ±2100, moved to −1800 and 2400.
  for (const double x : {-2100.0, 2100.0}) {
    EXPECT_GT(wallPoints(even.upper, x), 30U) << x;
    EXPECT_EQ(wallPoints(moved.upper, x), 0U) << x;
    EXPECT_GT(wallPoints(moved.upper, x + 300.0), 30U) << x;
  }
  p.chamber_wall_offset_mm = 2000.0;  // beyond length / (4 · cells)
  EXPECT_THROW((void)synthesizePair(p), Error);
}

TEST(SegmentSynth, InvalidParametersThrowNamingTheStage) {
  auto expectThrow = [](SynthParams p) {
    try {
      (void)synthesizePair(p);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.stage(), "synth");
      EXPECT_EQ(e.kind(), ErrorKind::InvalidInput);
    }
  };
  SynthParams p = smallParams(20'000);
  p.points = 10;
  expectThrow(p);
  p = smallParams(20'000);
  p.outlier_fraction = 0.9;
  expectThrow(p);
  p = smallParams(20'000);
  p.support_height_mm = 1500.0;
  expectThrow(p);
  p = smallParams(20'000);
  p.chamfer_mm = -1.0;
  expectThrow(p);
  p = smallParams(20'000);
  p.next_min_error_mm = 70.0;
  expectThrow(p);
  p = smallParams(20'000);
  p.stations = 0;
  expectThrow(p);
}

}  // namespace
}  // namespace towerscan::engine
