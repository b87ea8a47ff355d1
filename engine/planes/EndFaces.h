#pragma once
/// End faces of a segment scan: the segment axis from its side walls, then the upper
/// and lower end faces by the alpha-shape paper's height statistics along that axis.

#include "engine/core/Cloud.h"
#include "engine/core/FaceSide.h"
#include "engine/core/Geometry.h"
#include "engine/planes/PlaneSegmentation.h"
#include "engine/planes/SegmentAxis.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

struct EndFaceParams {
  /// Planes (for the axis and side walls) are found on an even subsample of at most this
  /// many points; face and wall points are then taken from the whole cloud.
  std::size_t plane_sample_points = 150000;
  /// RANSAC for the walls; min_points is raised to wall_min_share of the subsample.
  PlaneSegmentationParams planes = {.distance_threshold_mm = 10.0, .max_planes = 16};
  /// A plane is a wall candidate when it holds at least this share of the subsample.
  double wall_min_share = 0.01;
  /// The axis search: side-wall tilt, the standing search's cone about +Z, the fill that
  /// makes a plane a whole plate, and an up hint for segments lying on their side.
  SegmentAxisParams axis;
  /// Δh: the face is searched within this of the segment's robust top (bottom), mm; the outer
  /// walls are refitted on their points farther than this from both.
  double band_mm = 60.0;
  /// Candidates are thinned evenly to at most this many before the plane fit (and wall
  /// planes refitted on at most this many of their inliers): a plane from 40,000 points with
  /// 1 mm noise is good to microradians, and the fit's neighbour search costs the same on a
  /// dense face as on a sparse one.
  std::size_t max_fit_points = 40000;
  /// Radius filter of the candidates (the paper's r = 5σ_z, as a length), mm.
  double radius_mm = 25.0;
  /// Candidates with fewer neighbours within radius_mm are isolated noise. Face points
  /// are tested on a grid of radius_mm cells instead (fewer than this many others in the
  /// 3 × 3 cells around), so that the test costs one pass whatever the face's density.
  std::size_t min_neighbours = 3;
  /// RANSAC inlier distance of the face plane, mm.
  double fit_threshold_mm = 4.0;
  /// Iterative refit of the face and wall planes: points beyond k × rms are rejected.
  double reject_k = 2.5;
  /// Face points lie within this of the face plane, mm; 0 means 3 × the fit's rms
  /// (at least 1.5 mm).
  double face_tolerance_mm = 0.0;
  /// The face plane's normal lies within this of the axis, degrees.
  double max_face_tilt_deg = 3.0;
  /// A face slab must hold this many times the points of an equal slab face_probe_mm
  /// inside the segment: walls alone cut any plane, a face stands out of them.
  double min_face_contrast = 2.5;
  double face_probe_mm = 30.0;
  /// Fewer face points than this is no face.
  std::size_t min_face_points = 200;
  /// Face points lie within the outer walls' footprint widened by this, mm.
  double footprint_margin_mm = 50.0;
  std::uint64_t seed = 1;
  int threads = 1;
};

/// One end face, its plane and plan frame. The frame: z_axis = the segment axis (up);
/// x_axis along the section's longer side, signed so that x · world X ≥ 0 (when
/// |x · world X| < 1e-3, so that x · world Y > 0 instead), so two scans of adjacent
/// segments in one site frame name their corners alike; y = z × x; origin = the face
/// points' centroid projected onto the face plane.
struct EndFace {
  FaceSide side = FaceSide::Upper;
  Plane plane;  ///< normal oriented along the axis (up)
  FaceFrame frame;
  std::vector<std::uint32_t> indices;           ///< face points, into the input cloud
  std::vector<Eigen::Vector2d> plan_points_mm;  ///< the same points in the plan frame
  double rms_mm = 0.0;                          ///< RMS distance of the face points to the plane
  double contrast = 0.0;  ///< face slab points over those of the probe slab inside
  std::vector<std::string> warnings;
};

struct EndFacesResult {
  /// Unit, pointing up; for a segment lying on its side (lying), up as SegmentAxis decides.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  bool lying = false;
  /// Planes (of the subsample) that agree with the axis.
  std::size_t axis_planes = 0;
  /// The outer side walls found (up to four), normals pointing outward, inliers from
  /// the whole cloud (within planes.distance_threshold_mm), for the corner stage.
  std::vector<DetectedPlane> side_walls;
  /// Section size across the outer walls along the frames' x and y, mm (0 if unknown).
  double length_mm = 0.0;
  double width_mm = 0.0;
  std::optional<EndFace> upper;
  std::optional<EndFace> lower;
  std::vector<std::string> warnings;
  /// Points the stage's searches and fits ran on: the plane subsample and each face's
  /// fit candidates (bounded by plane_sample_points and max_fit_points), not the linear
  /// labelling passes over the whole cloud.
  std::size_t points_used = 0;
  double elapsed_ms = 0.0;
};

/// Finds the segment axis and both end faces. Throws Error("faces", "no detectable end
/// face …") when neither face is found, Error("faces", "no segment axis …") when the scan
/// is closed along every axis its planes fix (findSegmentAxis), and on an empty or tiny
/// cloud; a missing one of the two faces is a warning. Deterministic for a given seed, whatever the
/// thread count. Thread-safe.
[[nodiscard]] EndFacesResult extractEndFaces(const Cloud& cloud, const EndFaceParams& params);

}  // namespace towerscan::engine
