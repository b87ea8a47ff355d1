#pragma once
/// Virtual seating of segment N+1 on segment N when the two scans are in unrelated frames:
/// the contact frames of the two end faces, the crew's in-plane rules, the support facet
/// of the combined height field, and the correspondence of the corners by geometry.

#include "engine/core/Geometry.h"
#include "engine/pipeline/Analyze.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

/// How N+1 is carried into N's frame.
enum class PlacementMode {
  Seated,  ///< N+1's lower face set on N's upper face, as in erection (scans in any frames)
  Site,    ///< the files' common frame as it is (a physical trial assembly, a yard network)
};

/// The crew's rule for the in-plane placement (a shift and a turn about the face normal).
enum class SeatingRule {
  LeastSquaresCorners,  ///< least squares of the four corners
  CentroidLongSides,    ///< corner centroid on centroid, long-side directions aligned
  MinimaxCorners,       ///< the largest corner offset made as small as it can be
};

/// A face's contact frame: origin on the face plane (the face points' centroid), z the plane
/// normal (pointing up the segment axis), x the plan frame's x in the plane, y = z × x.
/// Coordinates in it ("seat coordinates") stay small whatever the scan's origin.
struct SeatFrame {
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< columns x, y, z in the scan frame

  [[nodiscard]] static SeatFrame of(const FaceAnalysis& face);
  [[nodiscard]] Eigen::Vector3d toSeat(const Eigen::Vector3d& scan_mm) const {
    return axes.transpose() * (scan_mm - origin_mm);
  }
  [[nodiscard]] Eigen::Vector3d toScan(const Eigen::Vector3d& seat_mm) const {
    return origin_mm + axes * seat_mm;
  }
  /// A plan-frame point of `face`, lifted onto its plane, in seat coordinates (x, y).
  [[nodiscard]] Eigen::Vector2d planToSeat(const FaceAnalysis& face,
                                           const Eigen::Vector2d& plan_mm) const;
  /// The inverse: seat (x, y) on the plane to `face`'s plan frame.
  [[nodiscard]] Eigen::Vector2d seatToPlan(const FaceAnalysis& face,
                                           const Eigen::Vector2d& seat_mm) const;
};

/// q = R(angle) · p + shift, in a face plane.
struct Rigid2d {
  double angle_rad = 0.0;
  Eigen::Vector2d shift_mm = Eigen::Vector2d::Zero();

  [[nodiscard]] Eigen::Matrix2d rotation() const {
    return Eigen::Rotation2Dd(angle_rad).toRotationMatrix();
  }
  [[nodiscard]] Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
    return rotation() * p + shift_mm;
  }
  [[nodiscard]] Eigen::Vector2d inverse(const Eigen::Vector2d& q) const {
    return rotation().transpose() * (q - shift_mm);
  }
};

/// The in-plane placement taking `next[j]` onto `base[j]` (corner j in CornerName order, N+1's
/// already renamed to N's names) by `rule`.
[[nodiscard]] Rigid2d placeInPlane(const std::array<Eigen::Vector2d, 4>& next,
                                   const std::array<Eigen::Vector2d, 4>& base, SeatingRule rule);

/// The plane z = slope · (x, y) + offset_mm that supports N+1.
struct SupportFacet {
  Eigen::Vector2d slope = Eigen::Vector2d::Zero();
  double offset_mm = 0.0;
  std::array<std::size_t, 3> cells{};  ///< indices of the three points it rests on (may repeat)
  [[nodiscard]] double at(const Eigen::Vector2d& xy) const { return slope.dot(xy) + offset_mm; }
};

/// The facet of the upper convex hull of `points` (x, y, combined height d) above `centre`:
/// where a rigid body whose weight acts through `centre` comes to rest on the field. Throws
/// Error("assembly", …) with fewer than three points or when `centre` lies outside them.
[[nodiscard]] SupportFacet supportFacet(const std::vector<Eigen::Vector3d>& points,
                                        const Eigen::Vector2d& centre);

struct OrientationParams {
  /// Rectangles whose length and width agree within this share are tried at 0/90/180/270°.
  double square_tolerance = 0.03;
  /// An outline point is matched when the other face has steel within this, mm: above the
  /// corner offsets a check reports, below the spacing of ribs and walls.
  double match_radius_mm = 50.0;
  /// The best candidate must beat the second by this many standard errors of the score...
  double min_margin = 3.0;
  /// ...and by this share of the outline (edge effects of a few mm move the match this much).
  double min_score_difference = 0.005;
  /// A hint further than this from every candidate's turn is reported, degrees.
  double hint_tolerance_deg = 20.0;
};

/// One face as the correspondence sees it, in its own seat coordinates.
struct OrientationFace {
  std::array<Eigen::Vector2d, 4> corners_mm{};
  /// Outline points (the face's sample, else its grid cell centres).
  std::vector<Eigen::Vector2d> outline_mm;
  /// The design x direction, in seat coordinates (unit), when the user gave it.
  std::optional<Eigen::Vector2d> design_x;
};

struct OrientationCandidate {
  double turn_deg = 0.0;  ///< N+1's plan frame turned by this about the axis against N's
  Rigid2d placement;      ///< by least squares of the renamed corners
  double score = 0.0;     ///< share of outline points matched, both ways (0–1)
  double score_sigma = 0.0;
  double corner_rms_mm = 0.0;
};

struct OrientationResult {
  std::vector<OrientationCandidate> candidates;
  std::size_t chosen = 0;
  double margin = 0.0;  ///< (best − second) / its standard error; infinite with one candidate
  bool ambiguous = false;
  bool hint_used = false;
  std::vector<std::string> warnings;
};

/// Which of N+1's corners sits on N's corner `base` at `turn_deg` (a multiple of 90°).
[[nodiscard]] CornerName pairedCorner(CornerName base, double turn_deg);

/// Chooses the turn of N+1 against N from how the whole outlines match (walls, ribs), not
/// from the scans' axes; the hints decide when the geometry cannot.
[[nodiscard]] OrientationResult chooseOrientation(const OrientationFace& base,
                                                  const OrientationFace& next,
                                                  const OrientationParams& params);

}  // namespace towerscan::engine
