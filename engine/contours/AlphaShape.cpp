// Alpha-shape contours after the alpha-shape paper (improved-alpha-shape-tower-sections),
// §3.1: circumcircles and the keep rule r_ijk < α (eqs. 10–11), multiscale shapes
// S_αi (eq. 12), their union (eq. 13) and the δ matching criterion (eq. 14).
//
// The triangulation is CGAL's Delaunay_triangulation_2 with exact predicates and
// inexact constructions: it is robust on near-cocircular scan points (2 mm grids are
// full of them), inserts a range with spatial sorting (about 1 s per million points),
// and gives face adjacency directly, which the ring tracing below walks. qhull_r (which
// PCL links) would do the triangulation too, but only as a lifted convex hull without
// adjacency in our terms and with joggling instead of exact predicates.
// Licence: CGAL's 2-D triangulation package is GPL-3.0-or-later (not LGPL), so a
// distributed towerscan binary that links this file is GPL-3.0-or-later.
//
// One triangulation serves every α: a triangle's critical radius is its circumradius
// (the paper's simple rule, not CGAL Alpha_shape_2's edge spectrum), so the alpha
// complex at α is a threshold on a precomputed array. Alpha complexes are nested in α,
// so the union of the α regions is just the largest α's region; what eq. 13 adds is the
// union of the boundary *point sets*, which keeps the small-α boundary points that cut
// into concavities and gaps the large α bridges.

#include "engine/contours/AlphaShape.h"

#include "engine/contours/RasterContour.h"
#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/spatial/KdTree.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <utility>

namespace towerscan::engine {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_with_info_2<std::int32_t, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;

constexpr const char* kStage = "contours";

double circumradius(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d ab = b - a;
  const Eigen::Vector2d ac = c - a;
  const double cross = std::abs(ab.x() * ac.y() - ab.y() * ac.x());
  if (cross == 0.0) return std::numeric_limits<double>::infinity();
  return ab.norm() * ac.norm() * (c - b).norm() / (2.0 * cross);
}

std::string formatMm(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void checkAlpha(double alpha_mm) {
  if (!(alpha_mm > 0.0) || !std::isfinite(alpha_mm)) {
    throw Error(kStage, "alpha must be a positive number of mm, got " + formatMm(alpha_mm));
  }
}

void warnIfSplit(const AlphaBoundary& boundary, double alpha_mm,
                 std::vector<std::string>& warnings) {
  const auto outers = static_cast<std::size_t>(std::count_if(
      boundary.rings.begin(), boundary.rings.end(), [](const Ring& r) { return r.is_outer; }));
  if (outers > 1) {
    warnings.push_back(std::to_string(outers) + " separate outer boundaries at alpha " +
                       formatMm(std::round(alpha_mm * 10.0) / 10.0) +
                       " mm: gaps split the face or stray points lie beside it");
  }
}

void warnIfSparse(const AlphaBoundary& boundary, double alpha_mm, std::size_t points,
                  std::vector<std::string>& warnings) {
  const double isolated = static_cast<double>(boundary.isolated_points) /
                          static_cast<double>(std::max<std::size_t>(points, 1));
  if (isolated > 0.05) {
    warnings.push_back(formatMm(std::round(isolated * 1000.0) / 10.0) +
                       " % of the points lie in no triangle at alpha " +
                       formatMm(std::round(alpha_mm * 10.0) / 10.0) +
                       " mm: alpha is small for the point spacing");
  }
}

void throwIfEmpty(const AlphaBoundary& boundary, double alpha_mm) {
  if (boundary.kept_triangles == 0) {
    throw Error(kStage, "alpha " + formatMm(alpha_mm) +
                            " mm keeps no triangle: it is below the point spacing");
  }
}

}  // namespace

AlphaSpectrum buildAlphaSpectrum(const std::vector<Eigen::Vector2d>& plan_points_mm) {
  if (plan_points_mm.size() < 3) {
    throw Error(kStage,
                "a contour needs at least 3 points, got " + std::to_string(plan_points_mm.size()));
  }
  if (plan_points_mm.size() >
      static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 2)) {
    throw Error(kStage, "too many points for one triangulation", ErrorKind::Unsupported);
  }
  std::vector<std::pair<Kernel::Point_2, std::uint32_t>> input;
  input.reserve(plan_points_mm.size());
  for (std::size_t i = 0; i < plan_points_mm.size(); ++i) {
    const Eigen::Vector2d& p = plan_points_mm[i];
    if (!p.allFinite()) throw Error(kStage, "point " + std::to_string(i) + " is not finite");
    input.emplace_back(Kernel::Point_2(p.x(), p.y()), static_cast<std::uint32_t>(i));
  }
  Delaunay dt;
  dt.insert(input.begin(), input.end());  // spatially sorted insertion
  if (dt.dimension() < 2) {
    throw Error(kStage, "the points are collinear or coincide: no area to contour");
  }

  AlphaSpectrum spectrum;
  spectrum.vertex_count = dt.number_of_vertices();
  spectrum.hull_vertex_count = dt.degree(dt.infinite_vertex());
  const std::size_t faces = dt.number_of_faces();
  spectrum.triangles.resize(faces);
  spectrum.neighbours.resize(faces);
  spectrum.circumradius_mm.resize(faces);
  std::int32_t next = 0;
  for (const auto face : dt.finite_face_handles()) face->info() = next++;
  for (const auto face : dt.finite_face_handles()) {
    const auto t = static_cast<std::size_t>(face->info());
    for (int i = 0; i < 3; ++i) {
      const auto slot = static_cast<std::size_t>(i);
      spectrum.triangles[t][slot] = face->vertex(i)->info();
      const auto across = face->neighbor(i);
      spectrum.neighbours[t][slot] = dt.is_infinite(across) ? -1 : across->info();
    }
    const auto& v = spectrum.triangles[t];
    spectrum.circumradius_mm[t] =
        circumradius(plan_points_mm[v[0]], plan_points_mm[v[1]], plan_points_mm[v[2]]);
  }
  return spectrum;
}

AlphaBoundary alphaBoundary(const AlphaSpectrum& spectrum,
                            const std::vector<Eigen::Vector2d>& plan_points_mm, double alpha_mm) {
  checkAlpha(alpha_mm);
  const std::size_t count = spectrum.triangles.size();
  std::vector<std::uint8_t> kept(count);
  std::vector<std::uint8_t> used(plan_points_mm.size(), 0);
  AlphaBoundary boundary;
  for (std::size_t t = 0; t < count; ++t) {
    kept[t] = spectrum.circumradius_mm[t] < alpha_mm ? 1 : 0;
    if (kept[t] == 0) continue;
    ++boundary.kept_triangles;
    for (const std::uint32_t v : spectrum.triangles[t]) used[v] = 1;
  }
  const auto isKept = [&](std::int32_t t) { return t >= 0 && kept[static_cast<std::size_t>(t)]; };
  const auto slotOf = [&](std::size_t t, std::uint32_t v) {
    const auto& tri = spectrum.triangles[t];
    return tri[0] == v ? std::size_t{0} : tri[1] == v ? std::size_t{1} : std::size_t{2};
  };

  // Edge (t, i) is the edge opposite vertex i of triangle t, directed
  // tri[i+1] → tri[i+2] so that t lies on its left.
  std::vector<std::uint8_t> traced(3 * count, 0);
  std::vector<std::uint8_t> on_boundary(plan_points_mm.size(), 0);
  for (std::size_t t0 = 0; t0 < count; ++t0) {
    if (kept[t0] == 0) continue;
    for (std::size_t i0 = 0; i0 < 3; ++i0) {
      if (traced[3 * t0 + i0] != 0 || isKept(spectrum.neighbours[t0][i0])) continue;
      Ring ring;
      std::size_t t = t0;
      std::size_t i = i0;
      do {
        traced[3 * t + i] = 1;
        const std::uint32_t from = spectrum.triangles[t][(i + 1) % 3];
        const std::uint32_t to = spectrum.triangles[t][(i + 2) % 3];
        ring.vertices_mm.push_back(plan_points_mm[from]);
        on_boundary[from] = 1;
        // Turn around `to` through kept triangles until the next boundary edge leaving it:
        // exact even where the region pinches to a single vertex.
        std::size_t k = (i + 2) % 3;
        for (;;) {
          const std::size_t out = (k + 2) % 3;
          const std::int32_t across = spectrum.neighbours[t][out];
          if (!isKept(across)) {
            i = out;
            break;
          }
          t = static_cast<std::size_t>(across);
          k = slotOf(t, to);
        }
      } while (t != t0 || i != i0);
      ring.is_outer = signedArea(ring) > 0.0;
      boundary.rings.push_back(std::move(ring));
    }
  }
  std::size_t used_count = 0;
  for (std::size_t v = 0; v < plan_points_mm.size(); ++v) {
    used_count += used[v];
    if (on_boundary[v] != 0) boundary.boundary_indices.push_back(static_cast<std::uint32_t>(v));
  }
  boundary.isolated_points = spectrum.vertex_count - used_count;
  return boundary;
}

ContourResult alphaShapeContour(const std::vector<Eigen::Vector2d>& plan_points_mm,
                                const AlphaShapeParams& params) {
  const Stopwatch watch;
  checkAlpha(params.alpha_mm);
  const AlphaSpectrum spectrum = buildAlphaSpectrum(plan_points_mm);
  AlphaBoundary boundary = alphaBoundary(spectrum, plan_points_mm, params.alpha_mm);
  throwIfEmpty(boundary, params.alpha_mm);

  ContourResult result;
  result.method = "alpha(alpha=" + formatMm(params.alpha_mm) + " mm)";
  warnIfSplit(boundary, params.alpha_mm, result.warnings);
  warnIfSparse(boundary, params.alpha_mm, plan_points_mm.size(), result.warnings);
  result.rings = std::move(boundary.rings);
  result.boundary_points_mm.reserve(boundary.boundary_indices.size());
  for (const std::uint32_t v : boundary.boundary_indices) {
    result.boundary_points_mm.push_back(plan_points_mm[v]);
  }
  finishContour(result);
  result.elapsed_ms = watch.elapsedMs();
  return result;
}

ContourResult multiscaleAlphaContour(const std::vector<Eigen::Vector2d>& plan_points_mm,
                                     const MultiscaleAlphaParams& params) {
  const Stopwatch watch;
  if (params.alphas_mm.empty()) throw Error(kStage, "multiscale alpha needs at least one alpha");
  for (const double alpha : params.alphas_mm) checkAlpha(alpha);
  if (!(params.delta_mm >= 0.0) || !std::isfinite(params.delta_mm)) {
    throw Error(kStage, "delta must be a finite, non-negative number of mm");
  }
  if (!(params.reference_spacing_mm >= 0.0) || !std::isfinite(params.reference_spacing_mm)) {
    throw Error(kStage, "the reference spacing must be a finite, non-negative number of mm");
  }
  const AlphaSpectrum spectrum = buildAlphaSpectrum(plan_points_mm);

  std::vector<double> alphas = params.alphas_mm;
  if (params.reference_spacing_mm > 0.0) {
    // The paper picks α "based on local point concentration"; here, on the face's spacing.
    const double scale = estimateSpacing(plan_points_mm) / params.reference_spacing_mm;
    for (double& alpha : alphas) alpha *= scale;
  }
  std::sort(alphas.begin(), alphas.end());
  alphas.erase(std::unique(alphas.begin(), alphas.end()), alphas.end());

  ContourResult result;
  std::vector<std::uint8_t> merged(plan_points_mm.size(), 0);  // eq. 13
  AlphaBoundary largest;
  for (const double alpha : alphas) {
    AlphaBoundary boundary = alphaBoundary(spectrum, plan_points_mm, alpha);
    if (boundary.kept_triangles == 0) {
      result.warnings.push_back("alpha " + formatMm(alpha) +
                                " mm keeps no triangle and adds nothing to the union");
      continue;
    }
    // A small α's boundary around isolated points is mostly sampling noise in the union.
    warnIfSparse(boundary, alpha, plan_points_mm.size(), result.warnings);
    for (const std::uint32_t v : boundary.boundary_indices) merged[v] = 1;
    if (alpha == alphas.back()) largest = std::move(boundary);
  }
  throwIfEmpty(largest, alphas.back());
  warnIfSplit(largest, alphas.back(), result.warnings);

  std::vector<Eigen::Vector2d> fused;
  for (std::size_t v = 0; v < plan_points_mm.size(); ++v) {
    if (merged[v] != 0) fused.push_back(plan_points_mm[v]);
  }
  if (params.delta_mm > 0.0 && !fused.empty()) {
    // Eq. 14: every face point within δ of a fused boundary point is a contour point.
    const KdTree2d tree(fused);
    for (std::size_t v = 0; v < plan_points_mm.size(); ++v) {
      if (merged[v] != 0 || tree.nearest(plan_points_mm[v]).distance_mm <= params.delta_mm)
        result.boundary_points_mm.push_back(plan_points_mm[v]);
    }
  } else {
    result.boundary_points_mm = std::move(fused);
  }

  std::ostringstream method;
  method << std::setprecision(3) << "multiscale_alpha(alphas=";
  for (std::size_t i = 0; i < alphas.size(); ++i) method << (i > 0 ? "," : "") << alphas[i];
  method << " mm, delta=" << params.delta_mm << " mm)";
  result.method = method.str();
  result.rings = std::move(largest.rings);
  finishContour(result);
  result.elapsed_ms = watch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
