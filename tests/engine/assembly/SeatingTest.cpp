#include "engine/assembly/Seating.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace towerscan::engine {
namespace {

using Corners2 = std::array<Eigen::Vector2d, 4>;

Corners2 rectangle(double l, double w) {
  return {Eigen::Vector2d(-l / 2, -w / 2), Eigen::Vector2d(l / 2, -w / 2),
          Eigen::Vector2d(l / 2, w / 2), Eigen::Vector2d(-l / 2, w / 2)};
}

double sumSquares(const Rigid2d& t, const Corners2& next, const Corners2& base) {
  double s = 0.0;
  for (std::size_t j = 0; j < 4; ++j) s += (t.apply(next[j]) - base[j]).squaredNorm();
  return s;
}

double largest(const Rigid2d& t, const Corners2& next, const Corners2& base) {
  double m = 0.0;
  for (std::size_t j = 0; j < 4; ++j) m = std::max(m, (t.apply(next[j]) - base[j]).norm());
  return m;
}

// The seated section: N's corners with fabrication offsets, N+1 far away and turned.
std::pair<Corners2, Corners2> randomPair(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> off(-40.0, 40.0);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  Corners2 base = rectangle(12600, 8400);
  Corners2 next = rectangle(12600, 8400);
  for (auto& c : base) c += Eigen::Vector2d(off(rng), off(rng));
  const Rigid2d away{angle(rng), Eigen::Vector2d(1e6 * off(rng), 1e5 * off(rng))};
  for (auto& c : next) c = away.apply(c + Eigen::Vector2d(off(rng), off(rng)));
  return {next, base};
}

TEST(Seating, LeastSquaresMatchesExhaustiveTurnSearch) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const auto [next, base] = randomPair(rng);
    const Rigid2d fit = placeInPlane(next, base, SeatingRule::LeastSquaresCorners);
    // Brute force: every turn on a grid, the shift that centres the corners.
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 200000; ++k) {
      Rigid2d t;
      t.angle_rad = -M_PI + 2.0 * M_PI * k / 200000.0;
      Eigen::Vector2d shift = Eigen::Vector2d::Zero();
      for (std::size_t j = 0; j < 4; ++j) shift += 0.25 * (base[j] - t.rotation() * next[j]);
      t.shift_mm = shift;
      best = std::min(best, sumSquares(t, next, base));
    }
    EXPECT_LE(sumSquares(fit, next, base), best + 1e-6);
    EXPECT_GT(sumSquares(fit, next, base), best - 1.0);  // the grid is fine: within 1 mm²
  }
}

TEST(Seating, MinimaxIsNoWorseThanAGridSearchAndLeastSquares) {
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    const auto [next, base] = randomPair(rng);
    const Rigid2d ls = placeInPlane(next, base, SeatingRule::LeastSquaresCorners);
    const Rigid2d mm = placeInPlane(next, base, SeatingRule::MinimaxCorners);
    EXPECT_LE(largest(mm, next, base), largest(ls, next, base) + 1e-9);
    // Brute force around the least-squares turn, with the shift on a fine grid.
    double best = std::numeric_limits<double>::infinity();
    for (int k = -100; k <= 100; ++k) {
      Rigid2d t;
      t.angle_rad = ls.angle_rad + 2e-5 * k;
      for (int sx = -60; sx <= 60; ++sx) {
        for (int sy = -60; sy <= 60; ++sy) {
          t.shift_mm = ls.shift_mm + Eigen::Vector2d(0.5 * sx, 0.5 * sy);
          best = std::min(best, largest(t, next, base));
        }
      }
    }
    EXPECT_LE(largest(mm, next, base), best + 1e-6);
  }
}

TEST(Seating, CentroidLongSidesAlignsTheLongSides) {
  std::mt19937_64 rng(13);
  const auto [next, base] = randomPair(rng);
  const Rigid2d t = placeInPlane(next, base, SeatingRule::CentroidLongSides);
  Eigen::Vector2d cn = Eigen::Vector2d::Zero();
  Eigen::Vector2d cb = Eigen::Vector2d::Zero();
  for (std::size_t j = 0; j < 4; ++j) {
    cn += 0.25 * t.apply(next[j]);
    cb += 0.25 * base[j];
  }
  EXPECT_LT((cn - cb).norm(), 1e-6);
  const Eigen::Vector2d un = t.rotation() * ((next[1] - next[0]) + (next[2] - next[3]));
  const Eigen::Vector2d ub = (base[1] - base[0]) + (base[2] - base[3]);
  EXPECT_NEAR(un.normalized().dot(ub.normalized()), 1.0, 1e-12);
}

TEST(Seating, SupportFacetMatchesBruteForceOverTriples) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> xy(-5000.0, 5000.0);
  std::normal_distribution<double> z(0.0, 0.5);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Eigen::Vector3d> pts(40);
    for (auto& p : pts) p = {xy(rng), xy(rng), z(rng)};
    const Eigen::Vector2d centre(0.2 * xy(rng), 0.2 * xy(rng));
    const SupportFacet facet = supportFacet(pts, centre);
    // Every point lies on or below the facet; the three it rests on touch it.
    for (const auto& p : pts) EXPECT_LE(p.z(), facet.at(p.head<2>()) + 1e-9);
    for (const std::size_t i : facet.cells)
      EXPECT_NEAR(pts[i].z(), facet.at(pts[i].head<2>()), 1e-9);
    // Brute force: the lowest plane through three points above all points, over the centre.
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < pts.size(); ++a) {
      for (std::size_t b = a + 1; b < pts.size(); ++b) {
        for (std::size_t c = b + 1; c < pts.size(); ++c) {
          Eigen::Matrix3d m;
          m << pts[a].x(), pts[a].y(), 1, pts[b].x(), pts[b].y(), 1, pts[c].x(), pts[c].y(), 1;
          if (std::abs(m.determinant()) < 1e-6) continue;
          const Eigen::Vector3d plane =
              m.inverse() * Eigen::Vector3d(pts[a].z(), pts[b].z(), pts[c].z());
          bool above = true;
          for (const auto& p : pts)
            above = above && p.z() <= plane.x() * p.x() + plane.y() * p.y() + plane.z() + 1e-9;
          if (above)
            best = std::min(best, plane.x() * centre.x() + plane.y() * centre.y() + plane.z());
        }
      }
    }
    EXPECT_NEAR(facet.at(centre), best, 1e-9);
  }
}

TEST(Seating, SupportFacetRefusesACentreOffTheSteel) {
  const std::vector<Eigen::Vector3d> pts = {
      {0, 0, 0}, {100, 0, 0.5}, {0, 100, 0.2}, {100, 100, 0.1}};
  EXPECT_THROW((void)supportFacet(pts, Eigen::Vector2d(500, 500)), Error);
  EXPECT_THROW((void)supportFacet({{0, 0, 0}, {1, 0, 0}}, Eigen::Vector2d(0, 0)), Error);
}

TEST(Seating, PairedCornersFollowTheTurn) {
  EXPECT_EQ(pairedCorner(CornerName::BottomLeft, 0), CornerName::BottomLeft);
  EXPECT_EQ(pairedCorner(CornerName::TopRight, 180), CornerName::BottomLeft);
  EXPECT_EQ(pairedCorner(CornerName::BottomRight, 90), CornerName::BottomLeft);
  EXPECT_EQ(pairedCorner(CornerName::BottomLeft, 270), CornerName::BottomRight);
}

TEST(Seating, SquareSectionIsAmbiguousOverFourTurns) {
  OrientationFace base;
  base.corners_mm = rectangle(8400, 8400);
  for (double x = -4200; x <= 4200; x += 20) {
    for (const double y : {-4180.0, 4180.0}) {
      base.outline_mm.emplace_back(x, y);
      base.outline_mm.emplace_back(y, x);
    }
  }
  OrientationFace next = base;
  const OrientationResult r = chooseOrientation(base, next, {});
  EXPECT_EQ(r.candidates.size(), 4U);
  EXPECT_TRUE(r.ambiguous);
  // With the hints the turn is known: N+1's design x lies along its seat y.
  base.design_x = Eigen::Vector2d::UnitX();
  next.design_x = Eigen::Vector2d::UnitY();
  const OrientationResult hinted = chooseOrientation(base, next, {});
  EXPECT_TRUE(hinted.hint_used);
  EXPECT_DOUBLE_EQ(hinted.candidates[hinted.chosen].turn_deg, 270.0);
}

}  // namespace
}  // namespace towerscan::engine
