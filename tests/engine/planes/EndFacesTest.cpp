#include "engine/planes/EndFaces.h"

#include "engine/core/Error.h"
#include "engine/synth/SegmentSynth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace towerscan::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

// A two-cell thin-walled box in its design frame: outer section 12.6 × 8.4 m, 60 mm
// plates, one chamber wall across the middle, z from 0 (lower face) to 6000 (upper
// face), sampled sparsely on the walls (both sides of every plate) and densely on the
// end faces, with 1 mm noise and uniform outliers around it; then placed by `pose`.
struct BoxOptions {
  bool faces = true;
  bool ground = false;       ///< a ground plane 400 mm below the lower face
  bool closed_ends = false;  ///< end faces as whole plates: a closed box, no segment
  /// As the seed-1 synthetic tower's segment 7: three cells (40 mm chamber walls at
  /// x = ±2100), the short sides' plates seen from outside only, and clutter in line with
  /// the outer wall at x = −L/2, 1.3–1.7 m past the section's side (about 5 % of that wall's
  /// points).
  bool wall_clutter = false;
  /// That clutter leans by this about its horizontal line at mid-height (staying within the
  /// wall's inlier slab), mrad.
  double clutter_lean_mrad = 0.0;
  /// As its segment 21: a plate of clutter parallel to the outer wall at y = +W/2, 1.95 m
  /// outside it, 2 m long and 1.9 m high, from 1.7 m below the lower face.
  bool beside_plate = false;
  /// As segment 21's clutter plane among the axis's planes: 3 × 4 m, 3 m outside the wall at
  /// x = +L/2, 2° off it in plan and 2.9 mrad out of plumb.
  bool tilted_plate = false;
  double outlier_share = 0.05;
  std::uint64_t seed = 1;
};

struct Box {
  Cloud cloud;
  std::vector<bool> on_face;  ///< per point: sampled from an end face
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

constexpr double kL = 12600.0, kW = 8400.0, kH = 6000.0, kT = 60.0;

Box makeBox(const Eigen::Isometry3d& pose, const Eigen::Vector3d& origin, const BoxOptions& o) {
  Box box;
  box.pose = pose;
  box.cloud.origin_mm = origin;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto add = [&](const Eigen::Vector3d& p, bool face) {
    const Eigen::Vector3d jitter(noise(rng), noise(rng), noise(rng));
    box.cloud.points.push_back(box.cloud.local(pose * (p + jitter)));
    box.on_face.push_back(face);
  };
  // Uniform points on an axis-aligned rectangle: `fixed` axis at `at`, the others in ranges.
  const auto rect = [&](int fixed, double at, Eigen::Vector2d r0, Eigen::Vector2d r1, double per_m2,
                        bool face) {
    const double area = (r0.y() - r0.x()) * (r1.y() - r1.x()) * 1e-6;
    std::uniform_real_distribution<double> a(r0.x(), r0.y()), b(r1.x(), r1.y());
    const auto count = static_cast<std::size_t>(area * per_m2);
    for (std::size_t k = 0; k < count; ++k) {
      Eigen::Vector3d p;
      p[fixed] = at;
      p[(fixed + 1) % 3] = a(rng);
      p[(fixed + 2) % 3] = b(rng);
      add(p, face);
    }
  };
  // Uniform points on a rectangle about `c`, half sizes h1, h2 along the unit e1, e2.
  const auto plate = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& e1,
                         const Eigen::Vector3d& e2, double h1, double h2, double per_m2) {
    std::uniform_real_distribution<double> a(-h1, h1), b(-h2, h2);
    const auto count = static_cast<std::size_t>(4e-6 * h1 * h2 * per_m2);
    for (std::size_t k = 0; k < count; ++k) add(c + a(rng) * e1 + b(rng) * e2, false);
  };
  const double x0 = kL / 2, y0 = kW / 2, xi = x0 - kT, yi = y0 - kT;
  constexpr double wall = 400.0, face = 4500.0;
  // rect(0, x, {y range}, {z range}); rect(1, y, {z range}, {x range}); rect(2, z, {x}, {y}).
  for (const double s : {-1.0, 1.0}) {
    rect(0, s * x0, {-y0, y0}, {0, kH}, wall, false);
    if (!o.wall_clutter) rect(0, s * xi, {-yi, yi}, {0, kH}, wall, false);
    rect(1, s * y0, {0, kH}, {-x0, x0}, wall, false);
    rect(1, s * yi, {0, kH}, {-xi, xi}, wall, false);
    if (o.wall_clutter) {
      for (const double c : {2080.0, 2120.0}) rect(0, s * c, {-yi, yi}, {0, kH}, wall, false);
    } else {
      rect(0, s * kT / 2, {-yi, yi}, {0, kH}, wall, false);  // the chamber wall
    }
  }
  if (o.faces && o.closed_ends) {
    for (const double z : {0.0, kH}) rect(2, z, {-x0, x0}, {-y0, y0}, face, true);
  } else if (o.faces) {
    for (const double z : {0.0, kH}) {
      rect(2, z, {-x0, x0}, {yi, y0}, face, true);
      rect(2, z, {-x0, x0}, {-y0, -yi}, face, true);
      rect(2, z, {xi, x0}, {-yi, yi}, face, true);
      rect(2, z, {-x0, -xi}, {-yi, yi}, face, true);
      if (o.wall_clutter) {
        for (const double c : {-2120.0, 2080.0}) rect(2, z, {c, c + 40.0}, {-yi, yi}, face, true);
      } else {
        rect(2, z, {-kT / 2, kT / 2}, {-yi, yi}, face, true);
      }
    }
  }
  if (o.wall_clutter)
    plate({-x0, y0 + 1500, kH / 2}, Eigen::Vector3d::UnitY(),
          Eigen::Vector3d(1e-3 * o.clutter_lean_mrad, 0, 1).normalized(), 200, kH / 2, wall);
  if (o.tilted_plate) {
    const Eigen::Vector3d in_plan(-std::sin(2.0 * kDeg), std::cos(2.0 * kDeg), 0.0);
    const Eigen::Vector3d n =
        Eigen::AngleAxisd(2.9e-3, in_plan) * Eigen::Vector3d(in_plan.y(), -in_plan.x(), 0.0);
    plate({x0 + 3000, 0, 2500}, in_plan, n.cross(in_plan), 1500, 2000, wall);
  }
  if (o.beside_plate) rect(1, y0 + 1950, {-1700, 200}, {-5700, -3700}, 4 * wall, false);
  if (o.ground) rect(2, -400.0, {-x0 - 3000, x0 + 3000}, {-y0 - 3000, y0 + 3000}, 150, false);
  const auto outliers =
      static_cast<std::size_t>(o.outlier_share * static_cast<double>(box.cloud.size()));
  std::uniform_real_distribution<double> ux(-x0 - 500, x0 + 500), uy(-y0 - 500, y0 + 500),
      uz(-500, kH + 500);
  for (std::size_t k = 0; k < outliers; ++k) add({ux(rng), uy(rng), uz(rng)}, false);
  return box;
}

Eigen::Isometry3d turned() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translate(Eigen::Vector3d(2.5e6, 1.1e6, 3e4));
  pose.rotate(Eigen::AngleAxisd(12.0 * kDeg, Eigen::Vector3d::UnitZ()));
  pose.rotate(Eigen::AngleAxisd(0.4 * kDeg, Eigen::Vector3d::UnitX()));
  return pose;
}

EndFaceParams params() {
  EndFaceParams p;
  p.threads = 2;
  return p;
}

void expectFaces(const Box& box, const EndFacesResult& r) {
  const Eigen::Matrix3d R = box.pose.linear();
  const Eigen::Vector3d up = R * Eigen::Vector3d::UnitZ();
  EXPECT_LT(angleDeg(r.axis, up), 0.02);
  ASSERT_TRUE(r.upper.has_value());
  ASSERT_TRUE(r.lower.has_value());
  EXPECT_NEAR(r.length_mm, kL, 5.0);
  EXPECT_NEAR(r.width_mm, kW, 5.0);

  ASSERT_EQ(r.side_walls.size(), 4u);
  for (const auto& w : r.side_walls) {
    const Eigen::Vector3d n = R.transpose() * w.plane.normal;  // design frame, outward
    const Eigen::Vector3d c = box.pose.inverse() * w.plane.point_mm;
    if (std::abs(n.x()) > 0.999) {
      EXPECT_NEAR(c.x(), std::copysign(kL / 2, n.x()), 1.0);
    } else {
      EXPECT_GT(std::abs(n.y()), 0.999);
      EXPECT_NEAR(c.y(), std::copysign(kW / 2, n.y()), 1.0);
    }
    EXPECT_GT(w.inliers.size(), 10000u);
  }

  for (const auto* face : {&*r.upper, &*r.lower}) {
    const double z = face->side == FaceSide::Upper ? kH : 0.0;
    EXPECT_LT(angleDeg(face->plane.normal, up), 0.02);
    EXPECT_LT(std::abs(face->plane.signedDistance(box.pose * Eigen::Vector3d(0, 0, z))), 0.5);
    EXPECT_LT(std::abs(face->plane.signedDistance(box.pose * Eigen::Vector3d(kL / 2, 4000, z))),
              0.5);
    EXPECT_LT(face->rms_mm, 1.3);
    // The frame: x along the long side (design x, which has x · X > 0 here), right-handed.
    EXPECT_LT(angleDeg(face->frame.x_axis, R * Eigen::Vector3d::UnitX()), 0.02);
    EXPECT_LT(angleDeg(face->frame.z_axis, up), 0.02);
    EXPECT_NEAR(face->frame.x_axis.cross(face->frame.y_axis).dot(face->frame.z_axis), 1.0, 1e-9);
    EXPECT_LT(std::abs(face->plane.signedDistance(face->frame.origin_mm)), 1e-6);

    // Face points: nearly all true face points of this face, little else.
    std::size_t true_face = 0;
    for (const auto i : face->indices) {
      const Eigen::Vector3d d = box.pose.inverse() * box.cloud.world(i);
      true_face += box.on_face[i] && std::abs(d.z() - z) < 10.0;
    }
    std::size_t expected = 0;
    for (std::size_t i = 0; i < box.cloud.size(); ++i) {
      const Eigen::Vector3d d = box.pose.inverse() * box.cloud.world(i);
      expected += box.on_face[i] && std::abs(d.z() - z) < 10.0;
    }
    EXPECT_GT(static_cast<double>(true_face), 0.99 * static_cast<double>(expected));
    EXPECT_GT(static_cast<double>(true_face), 0.97 * static_cast<double>(face->indices.size()));

    // Plan points span the section.
    ASSERT_EQ(face->plan_points_mm.size(), face->indices.size());
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (const auto& p : face->plan_points_mm) {
      xmin = std::min(xmin, p.x());
      xmax = std::max(xmax, p.x());
      ymin = std::min(ymin, p.y());
      ymax = std::max(ymax, p.y());
    }
    EXPECT_NEAR(xmax - xmin, kL, 8.0);
    EXPECT_NEAR(ymax - ymin, kW, 8.0);
  }
}

TEST(EndFaces, AxisAlignedBox) {
  const Box box = makeBox(Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), {});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
  EXPECT_GT(r.upper->frame.origin_mm.z(), kH - 1.0);
  EXPECT_LT(r.lower->frame.origin_mm.z(), 1.0);
}

TEST(EndFaces, TurnedTiltedAndOffsetBox) {
  const Box box = makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.seed = 2});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
}

TEST(EndFaces, GroundBelowTheLowerFaceIsNotTheFace) {
  const Box box =
      makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.ground = true, .seed = 3});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
}

// Issue 18: that wall's plane reached past the other walls' span and was dropped, so the
// chamber wall became the outer wall on that side, and the footprint cut the face there.
TEST(EndFaces, ClutterInLineWithAnOuterWallLeavesTheWallAndTheWholeFace) {
  const Box box =
      makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.wall_clutter = true, .seed = 5});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
}

// Issue 18: that plate, outermost of its family, within the span of the walls across it and
// with nothing behind it, was taken for the outer wall, so the corners of that side had no wall
// points near the face. It lies beyond the ends of the walls across it; the outer wall does not.
TEST(EndFaces, APlateBesideTheSegmentBeyondTheWallsAcrossItIsNoOuterWall) {
  const Box box =
      makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.beside_plate = true, .seed = 6});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
}

// Both at once: clutter in line with one outer wall past the corner lengthens that wall
// towards the plate beside the wall across it; the plate still lies beyond its reach.
TEST(EndFaces, APlateBesideTheSegmentAndClutterInLineWithTheWallAcrossIt) {
  const Box box = makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4),
                          {.wall_clutter = true, .beside_plate = true, .seed = 6});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
}

// The axis against the box's, µrad.
double axisErrorUrad(const Box& box, const EndFacesResult& r) {
  return 1e6 * r.axis.cross(box.pose.linear() * Eigen::Vector3d::UnitZ()).norm();
}

// Issue 18, segment 7: clutter in line with an outer wall past the corner, in that wall's inlier
// slab but leaning, tilted the wall refitted on it (and the axis with it: 22.5 µrad before).
TEST(EndFaces, ClutterInLineWithAnOuterWallTiltsNeitherTheWallNorTheAxis) {
  const Box box = makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4),
                          {.wall_clutter = true, .clutter_lean_mrad = 2.5, .seed = 7});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
  const Eigen::Vector3d up = box.pose.linear() * Eigen::Vector3d::UnitZ();
  // Each wall plumb to its points' noise (before: the wall with the clutter 129 µrad off).
  for (const auto& w : r.side_walls) EXPECT_LT(1e6 * std::abs(w.plane.normal.dot(up)), 15.0);
  EXPECT_LT(axisErrorUrad(box, r), 12.0);
}

// Issue 18, segment 21: a clutter plane out of plumb among the sample's planes along the axis,
// though no outer wall, tilted the axis fitted to all of them (108 µrad before).
TEST(EndFaces, AClutterPlaneOutOfPlumbDoesNotTiltTheAxis) {
  const Box box =
      makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.tilted_plate = true, .seed = 8});
  const auto r = extractEndFaces(box.cloud, params());
  expectFaces(box, r);
  EXPECT_LT(axisErrorUrad(box, r), 12.0);
}

TEST(EndFaces, SameAnswerForTheSameSeedWhateverTheThreads) {
  const Box box = makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.seed = 4});
  const auto a = extractEndFaces(box.cloud, params());
  EndFaceParams one_thread = params();
  one_thread.threads = 1;
  const auto b = extractEndFaces(box.cloud, one_thread);  // nor on the thread count
  ASSERT_TRUE(a.upper && b.upper);
  EXPECT_EQ(a.upper->indices, b.upper->indices);
  EXPECT_EQ(a.upper->plane.normal, b.upper->plane.normal);
}

TEST(EndFaces, FrameXFollowsWorldXWhateverTheYaw) {
  // Turned by 200°, the design x points along −X: the frame's x must flip to keep x · X ≥ 0.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.rotate(Eigen::AngleAxisd(200.0 * kDeg, Eigen::Vector3d::UnitZ()));
  const Box box = makeBox(pose, Eigen::Vector3d::Zero(), {.seed = 5});
  const auto r = extractEndFaces(box.cloud, params());
  ASSERT_TRUE(r.upper && r.lower);
  EXPECT_LT(angleDeg(r.upper->frame.x_axis, -(pose.linear() * Eigen::Vector3d::UnitX())), 0.02);
  EXPECT_GT(r.upper->frame.x_axis.x(), 0.0);
  EXPECT_EQ(r.upper->frame.x_axis, r.lower->frame.x_axis);
}

TEST(EndFaces, OpenBoxWithoutEndFacesThrows) {
  const Box box = makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.faces = false});
  try {
    const auto r = extractEndFaces(box.cloud, params());
    const auto& f = r.upper ? *r.upper : *r.lower;
    FAIL() << "expected Error, got a face of " << f.indices.size() << " points, contrast "
           << f.contrast << ", rms " << f.rms_mm;
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "faces");
    EXPECT_NE(e.message().find("no detectable end face"), std::string::npos);
  }
}

TEST(EndFaces, NoiseAloneThrows) {
  Cloud cloud;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<float> u(-3000.0f, 3000.0f);
  for (int k = 0; k < 20000; ++k) cloud.points.emplace_back(u(rng), u(rng), u(rng));
  EXPECT_THROW((void)extractEndFaces(cloud, params()), Error);
}

TEST(EndFaces, AFlatPlaneIsOneFaceNotTwo) {
  Cloud cloud;
  cloud.origin_mm = {1e6, 1e6, 500};
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<float> u(-1000.0f, 1000.0f);
  std::normal_distribution<float> noise(0.0f, 0.5f);
  for (int k = 0; k < 20000; ++k) cloud.points.emplace_back(u(rng), u(rng), noise(rng));
  const auto r = extractEndFaces(cloud, params());
  ASSERT_TRUE(r.upper.has_value());
  EXPECT_FALSE(r.lower.has_value());
  EXPECT_LT(angleDeg(r.upper->plane.normal, Eigen::Vector3d::UnitZ()), 0.1);
  EXPECT_NEAR(r.upper->plane.signedDistance(cloud.origin_mm), 0.0, 0.1);
  EXPECT_GT(r.upper->indices.size(), 19000u);
  EXPECT_FALSE(r.warnings.empty());  // no walls, world Z, flat
}

TEST(EndFaces, TinyScanThrows) {
  Cloud cloud;
  cloud.points.assign(50, LocalPoint(0, 0, 0));
  EXPECT_THROW((void)extractEndFaces(cloud, params()), Error);
}

// Raw synth scans (ground, supports, hall wall, clutter, 6 % outliers, no preprocessing):
// the compared face of each scan against its truth.
void expectSynthFaces(const SynthParams& sp) {
  const SynthPair pair = synthesizePair(sp);
  for (const SynthScan* scan : {&pair.upper, &pair.lower}) {
    const auto r = extractEndFaces(scan->cloud, params());
    const FaceTruth& truth = scan->face;
    const auto& face = truth.side == FaceSide::Upper ? r.upper : r.lower;
    ASSERT_TRUE(face.has_value());
    EXPECT_EQ(r.side_walls.size(), 4u);
    // Truth normals point out of the segment, ours along the axis (up).
    const double out = truth.side == FaceSide::Upper ? 1.0 : -1.0;
    EXPECT_LT(angleDeg(face->plane.normal, out * truth.plane.normal), 0.02);
    for (const auto& c : truth.corners_mm) EXPECT_LT(std::abs(face->plane.signedDistance(c)), 0.5);
    EXPECT_LT(angleDeg(face->frame.x_axis, truth.frame.x_axis), 0.5);
    EXPECT_LT(angleDeg(face->frame.z_axis, truth.frame.z_axis), 0.2);
    std::size_t labelled = 0;
    for (const auto i : face->indices) labelled += scan->labels[i] == SynthSurface::EndFace;
    const auto truth_points =
        scan->points_by_surface[static_cast<std::size_t>(SynthSurface::EndFace)];
    EXPECT_GT(static_cast<double>(labelled), 0.9 * static_cast<double>(face->indices.size()));
    EXPECT_GT(static_cast<double>(labelled), 0.95 * static_cast<double>(truth_points));
    EXPECT_NEAR(r.length_mm, sp.length_mm, 20.0);
    EXPECT_NEAR(r.width_mm, sp.width_mm, 20.0);
  }
}

TEST(EndFaces, SynthPairSharp) {
  SynthParams sp;
  sp.points = 300'000;
  sp.labels = true;
  sp.threads = 2;
  expectSynthFaces(sp);
}

TEST(EndFaces, SynthPairChamferedTurnedTiltedOffset) {
  SynthParams sp;
  sp.points = 300'000;
  sp.labels = true;
  sp.threads = 2;
  sp.seed = 7;
  sp = chamferedTurnedTiltedOffset(sp);
  expectSynthFaces(sp);
}

}  // namespace
}  // namespace towerscan::engine

namespace towerscan::engine {
namespace {

// The box lying on its side: turned 90° about X (its axis along world −Y), far from the
// origin, 1 m above a horizontal ground that reaches 3 m beyond it (no preprocessing).
Box lyingBox(std::uint64_t seed) {
  const Eigen::Vector3d at(2.5e6, 1.1e6, 3e4);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translate(at);
  pose.rotate(Eigen::AngleAxisd(90.0 * kDeg, Eigen::Vector3d::UnitX()));
  Box box = makeBox(pose, at, {.seed = seed});
  std::mt19937_64 rng(seed + 100);
  std::uniform_real_distribution<double> x(-kL / 2 - 3000, kL / 2 + 3000), y(-kH - 3000, 3000);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double ground_z = -kW / 2 - 1000.0;
  for (int k = 0; k < 60000; ++k) {
    box.cloud.points.push_back(
        box.cloud.local(at + Eigen::Vector3d(x(rng), y(rng), ground_z + noise(rng))));
    box.on_face.push_back(false);
  }
  return box;
}

TEST(EndFacesLying, AxisFoundAndTheUpHintNamesTheUpperFace) {
  const Box box = lyingBox(21);
  EndFaceParams p = params();
  p.axis.up_hint = box.pose.linear() * Eigen::Vector3d::UnitZ();
  const auto r = extractEndFaces(box.cloud, p);
  EXPECT_TRUE(r.lying);
  expectFaces(box, r);  // upper at the design top, as the hint says
  EXPECT_TRUE(std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
    return w.find("lies on its side") != std::string::npos;
  }));
}

TEST(EndFacesLying, WithoutAHintUpperIsTheEndTowardsPositiveWorldAxis) {
  const Box box = lyingBox(12);
  const auto r = extractEndFaces(box.cloud, params());
  EXPECT_TRUE(r.lying);
  EXPECT_LT(angleDeg(r.axis, Eigen::Vector3d::UnitY()), 0.02);  // design +Z is world −Y
  ASSERT_TRUE(r.upper && r.lower);
  EXPECT_LT(std::abs(r.upper->plane.signedDistance(box.pose * Eigen::Vector3d(0, 0, 0))), 0.5);
  EXPECT_LT(std::abs(r.lower->plane.signedDistance(box.pose * Eigen::Vector3d(0, 0, kH))), 0.5);
  EXPECT_EQ(r.side_walls.size(), 4u);
  EXPECT_NEAR(r.length_mm, kL, 5.0);
  EXPECT_NEAR(r.width_mm, kW, 5.0);
}

TEST(EndFacesLying, StandingBoxIsNotTakenForLying) {
  const Box box =
      makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.ground = true, .seed = 13});
  const auto r = extractEndFaces(box.cloud, params());
  EXPECT_FALSE(r.lying);
  for (const auto& w : r.warnings) EXPECT_EQ(w.find("lies on its side"), std::string::npos) << w;
}

TEST(EndFacesLying, AClosedBoxHasNoSegmentAxisAndIsRefused) {
  const Box box =
      makeBox(turned(), Eigen::Vector3d(2.5e6, 1.1e6, 3e4), {.closed_ends = true, .seed = 14});
  try {
    const auto r = extractEndFaces(box.cloud, params());
    FAIL() << "expected Error, got an axis " << r.axis.transpose();
  } catch (const Error& e) {
    EXPECT_EQ(e.stage(), "faces");
    EXPECT_NE(e.message().find("no segment axis"), std::string::npos) << e.message();
  }
}

}  // namespace
}  // namespace towerscan::engine
