#pragma once
/// Alpha-shape contours of an end face (the alpha-shape paper, §3.1): the conventional
/// shape at one α and the multiscale shape fused over several α, both read off one
/// Delaunay triangulation.

#include "engine/contours/Contour.h"
#include "engine/core/Geometry.h"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace towerscan::engine {

/// The Delaunay triangulation of a face with each triangle's critical radius: the alpha
/// complex at any α is the set of triangles whose circumradius is below α, so every α is a
/// threshold on this one structure.
struct AlphaSpectrum {
  /// Input-point indices of each finite triangle, counter-clockwise.
  std::vector<std::array<std::uint32_t, 3>> triangles;
  /// Triangle across the edge opposite vertex i, or -1 outside the convex hull.
  std::vector<std::array<std::int32_t, 3>> neighbours;
  /// Circumradius of each triangle, mm (eqs. 10–11).
  std::vector<double> circumradius_mm;
  /// Distinct input points (duplicates share one vertex).
  std::size_t vertex_count = 0;
  /// Vertices on the convex hull.
  std::size_t hull_vertex_count = 0;
};

/// Triangulates the plan points. Throws Error("contours", …) for fewer than three
/// distinct points or collinear input. Every function here is reentrant (no shared state).
[[nodiscard]] AlphaSpectrum buildAlphaSpectrum(const std::vector<Eigen::Vector2d>& plan_points_mm);

/// The boundary of the alpha complex at one α.
struct AlphaBoundary {
  /// Closed loops of boundary edges, kept triangles on the left: outer rings come out
  /// counter-clockwise and holes clockwise.
  std::vector<Ring> rings;
  /// Input indices of the boundary vertices, ascending, each once.
  std::vector<std::uint32_t> boundary_indices;
  std::size_t kept_triangles = 0;
  /// Input points that are a vertex of no kept triangle (isolated at this α).
  std::size_t isolated_points = 0;
};

/// Boundary of the triangles with circumradius < alpha_mm (eq. 11): an edge is on the
/// boundary when exactly one of its two triangles is kept.
[[nodiscard]] AlphaBoundary alphaBoundary(const AlphaSpectrum& spectrum,
                                          const std::vector<Eigen::Vector2d>& plan_points_mm,
                                          double alpha_mm);

struct AlphaShapeParams {
  /// Alpha radius, mm: a triangle is kept when its circumradius is below it. Needs to
  /// exceed the point spacing; 10 mm suits 2–5 mm spacing.
  double alpha_mm = 10.0;
};

/// The conventional alpha shape. Throws Error("contours", …) on degenerate input or
/// when no triangle survives alpha_mm.
[[nodiscard]] ContourResult alphaShapeContour(const std::vector<Eigen::Vector2d>& plan_points_mm,
                                              const AlphaShapeParams& params);

struct MultiscaleAlphaParams {
  /// Alpha radii, mm (the paper's 5, 10 and 20 mm); fused by union (eqs. 12–13).
  std::vector<double> alphas_mm = {5.0, 10.0, 20.0};
  /// Matching distance δ of eq. 14, mm: a face point within δ of a fused boundary point
  /// is a contour point too. 0 keeps the fused points only.
  double delta_mm = 1.0;
  /// The point spacing the alphas were chosen for, mm (the paper's scans: about 2 mm).
  /// When positive, the alphas are scaled by the face's estimated spacing over this, so
  /// they keep their meaning on sparser or denser faces; 0 uses alphas_mm as given.
  double reference_spacing_mm = 0.0;
};

/// The multiscale alpha shape: boundary points are the union of each α's boundary
/// points widened by δ (eqs. 12–14); rings come from the largest α, whose region is the
/// union of all the α regions since alpha complexes are nested. Throws as alphaShapeContour.
[[nodiscard]] ContourResult multiscaleAlphaContour(
    const std::vector<Eigen::Vector2d>& plan_points_mm, const MultiscaleAlphaParams& params);

}  // namespace towerscan::engine
