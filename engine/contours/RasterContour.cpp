// Raster contours after the gradient-contour paper (plane-segmentation-gradient-contours),
// §2.2: the plan points as an image (eq. 10), Gaussian smoothing (eqs. 11–12),
// central-difference gradients (eqs. 13–14), magnitude and direction (eqs. 15–16),
// non-maximum suppression along the gradient and back-projection to plan coordinates
// (the caller lifts them to 3-D with FaceFrame::toScan, the inverse of eq. 9).
//
// Beyond the paper: the pixel comes from the point spacing, a closing fills pixels the
// sampling missed, and edge points are placed to sub-pixel accuracy by a quadratic fit
// of the gradient magnitude across the edge. The rings are the occupancy mask's outlines
// (cv::findContours), moved out by half a pixel from the boundary pixels' centres onto
// the mask edge.

#include "engine/contours/RasterContour.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

namespace towerscan::engine {
namespace {

constexpr const char* kStage = "contours";

struct Box {
  Eigen::Vector2d min_mm;
  Eigen::Vector2d max_mm;
};

Box boxOf(const std::vector<Eigen::Vector2d>& points) {
  Box box{points.front(), points.front()};
  for (const Eigen::Vector2d& p : points) {
    if (!p.allFinite()) throw Error(kStage, "a plan point is not finite");
    box.min_mm = box.min_mm.cwiseMin(p);
    box.max_mm = box.max_mm.cwiseMax(p);
  }
  return box;
}

/// Spacing from the share f of points that start a new cell of size h: with Poisson
/// sampling at λ points per cell, f = (1 − e^−λ)/λ and the spacing is h/√λ. Reading
/// every `stride`-th point thins the sampling by that factor, and the spacing by its root.
double spacingFromOccupancy(const std::vector<Eigen::Vector2d>& points, const Box& box,
                            double cell_mm, std::size_t stride) {
  const Eigen::Vector2d extent = box.max_mm - box.min_mm;
  const double inverse = 1.0 / cell_mm;
  const auto cols = static_cast<std::size_t>(extent.x() * inverse) + 1;
  const auto rows = static_cast<std::size_t>(extent.y() * inverse) + 1;
  thread_local std::vector<std::uint8_t> seen;
  seen.assign(cols * rows, 0);
  std::size_t occupied = 0;
  std::size_t read = 0;
  for (std::size_t i = 0; i < points.size(); i += stride, ++read) {
    const Eigen::Vector2d& p = points[i];
    const auto c = std::min(cols - 1, static_cast<std::size_t>((p.x() - box.min_mm.x()) * inverse));
    const auto r = std::min(rows - 1, static_cast<std::size_t>((p.y() - box.min_mm.y()) * inverse));
    std::uint8_t& cell = seen[r * cols + c];
    occupied += cell == 0 ? 1 : 0;
    cell = 1;
  }
  const double f = static_cast<double>(occupied) / static_cast<double>(read);
  double lo = 1.0;  // at most one point per cell: the spacing is at most the cell
  double hi = 1e7;
  for (int i = 0; i < 60; ++i) {
    const double mid = std::sqrt(lo * hi);
    ((1.0 - std::exp(-mid)) / mid > f ? lo : hi) = mid;
  }
  return cell_mm / std::sqrt(std::sqrt(lo * hi) * static_cast<double>(stride));
}

double spacingOf(const std::vector<Eigen::Vector2d>& points, const Box& box) {
  const Eigen::Vector2d extent = box.max_mm - box.min_mm;
  const double area = extent.x() * extent.y();
  if (!(area > 0.0)) throw Error(kStage, "the face has no area: its points are collinear");
  // The bounding-box density overrates the spacing of a thin ring; two passes at twice
  // the previous estimate bring the cells down to the walls' scale. The first, coarse
  // pass reads a thinned sample.
  const double bbox_spacing = std::sqrt(area / static_cast<double>(points.size()));
  const std::size_t stride =
      std::max<std::size_t>(1, std::min<std::size_t>(8, points.size() / 2000));
  const double coarse = spacingFromOccupancy(points, box, 2.0 * bbox_spacing, stride);
  return spacingFromOccupancy(points, box, 2.0 * coarse, 1);
}

/// Image buffers kept per thread, so repeated faces of similar size do not allocate.
struct Workspace {
  cv::Mat mask;
  cv::Mat closed;
  cv::Mat smooth;
  std::vector<std::uint8_t> tiles;
};

/// Side of the square tiles that mark where the face is, pixels: the gradient pass visits
/// only tiles near occupied ones, since a thin ring leaves most of its image empty.
constexpr int kTile = 16;

/// Images above this many pixels are freed after the call rather than kept for the next:
/// a 4 Mpx face costs 12 MB of buffers per thread, a 64 Mpx one would cost 190 MB.
constexpr std::size_t kKeptPixels = 4'000'000;

/// Frees the thread's buffers on leaving rasterContour when the image was large.
struct ReleaseIfLarge {
  Workspace& ws;
  std::size_t pixels;
  ~ReleaseIfLarge() {
    if (pixels > kKeptPixels) ws = Workspace{};
  }
};

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// Moves a ring traced through boundary-pixel centres out by `offset` (the material is on
/// the ring's left in both orientations), mitred at the vertices.
void offsetRing(Ring& ring, double offset) {
  const auto& v = ring.vertices_mm;
  const std::size_t n = v.size();
  std::vector<Eigen::Vector2d> moved(n);
  const auto rightNormal = [](const Eigen::Vector2d& d) {
    return Eigen::Vector2d(d.y(), -d.x()).normalized();
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d n1 = rightNormal(v[i] - v[(i + n - 1) % n]);
    const Eigen::Vector2d n2 = rightNormal(v[(i + 1) % n] - v[i]);
    const double cosine = std::max(n1.dot(n2), -0.5);  // limits spikes at sharp turns
    moved[i] = v[i] + offset * (n1 + n2) / (1.0 + cosine);
  }
  ring.vertices_mm = std::move(moved);
}

}  // namespace

double estimateSpacing(const std::vector<Eigen::Vector2d>& plan_points_mm) {
  if (plan_points_mm.size() < 3) throw Error(kStage, "a spacing needs at least 3 points");
  return spacingOf(plan_points_mm, boxOf(plan_points_mm));
}

ContourResult rasterContour(const std::vector<Eigen::Vector2d>& plan_points_mm,
                            const RasterContourParams& params) {
  const Stopwatch watch;
  if (plan_points_mm.size() < 3) {
    throw Error(kStage,
                "a contour needs at least 3 points, got " + std::to_string(plan_points_mm.size()));
  }
  if (!(params.pixel_mm >= 0.0) || !(params.pixel_per_spacing > 0.0) || !(params.sigma_px > 0.0) ||
      params.close_px < 0) {
    throw Error(kStage, "raster parameters must be positive");
  }
  const Box box = boxOf(plan_points_mm);
  const double pixel = params.pixel_mm > 0.0
                           ? params.pixel_mm
                           : params.pixel_per_spacing * spacingOf(plan_points_mm, box);
  const int margin = static_cast<int>(std::ceil(3.0 * params.sigma_px)) + params.close_px + 2;
  const Eigen::Vector2d extent = box.max_mm - box.min_mm;
  const double cols_d = std::floor(extent.x() / pixel) + 1.0 + 2.0 * margin;
  const double rows_d = std::floor(extent.y() / pixel) + 1.0 + 2.0 * margin;
  if (cols_d * rows_d > static_cast<double>(params.max_image_px)) {
    throw Error(kStage,
                "a " + formatNumber(pixel) + " mm pixel needs a " + formatNumber(cols_d) + " x " +
                    formatNumber(rows_d) + " image, above the limit; choose a larger pixel_mm",
                ErrorKind::Unsupported);
  }
  const int cols = static_cast<int>(cols_d);
  const int rows = static_cast<int>(rows_d);
  const Eigen::Vector2d origin = box.min_mm - Eigen::Vector2d::Constant(margin * pixel);

  // Eq. 10: u along x, v along y; the image keeps the plan's handedness.
  thread_local Workspace ws;
  const ReleaseIfLarge release{ws, static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)};
  ws.mask.create(rows, cols, CV_8U);
  ws.mask.setTo(0);
  const int tile_cols = (cols + kTile - 1) / kTile;
  const int tile_rows = (rows + kTile - 1) / kTile;
  ws.tiles.assign(static_cast<std::size_t>(tile_cols * tile_rows), 0);
  const double inverse = 1.0 / pixel;
  for (const Eigen::Vector2d& p : plan_points_mm) {
    const int c = static_cast<int>((p.x() - origin.x()) * inverse);
    const int r = static_cast<int>((p.y() - origin.y()) * inverse);
    ws.mask.at<std::uint8_t>(r, c) = 255;
    ws.tiles[static_cast<std::size_t>((r / kTile) * tile_cols + c / kTile)] = 1;
  }
  const cv::Mat* occupancy = &ws.mask;
  if (params.close_px > 0) {
    const int size = 2 * params.close_px + 1;
    cv::morphologyEx(ws.mask, ws.closed, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size)));
    occupancy = &ws.closed;
  }

  // Eqs. 11–12.
  const int kernel = 2 * static_cast<int>(std::ceil(3.0 * params.sigma_px)) + 1;
  cv::GaussianBlur(*occupancy, ws.smooth, cv::Size(kernel, kernel), params.sigma_px,
                   params.sigma_px, cv::BORDER_CONSTANT);

  // Tiles within reach of the blur and closing of an occupied tile.
  const int reach = (margin + kTile - 1) / kTile;
  std::vector<std::uint8_t> active(ws.tiles.size(), 0);
  for (int tr = 0; tr < tile_rows; ++tr) {
    for (int tc = 0; tc < tile_cols; ++tc) {
      if (ws.tiles[static_cast<std::size_t>(tr * tile_cols + tc)] == 0) continue;
      for (int r = std::max(0, tr - reach); r <= std::min(tile_rows - 1, tr + reach); ++r) {
        for (int c = std::max(0, tc - reach); c <= std::min(tile_cols - 1, tc + reach); ++c) {
          active[static_cast<std::size_t>(r * tile_cols + c)] = 1;
        }
      }
    }
  }

  // A straight edge blurred by σ has a peak slope of 255/(σ√(2π)) per pixel; the
  // differences below are twice the central differences of eqs. 13–14.
  const double peak = 2.0 * 255.0 / (params.sigma_px * std::sqrt(2.0 * std::numbers::pi));
  const double threshold = params.min_gradient_ratio * peak;
  const int threshold_sq = static_cast<int>(std::ceil(threshold * threshold));
  const auto gradient = [&](int r, int c) {  // eqs. 13–14
    const std::uint8_t* row = ws.smooth.ptr<std::uint8_t>(r);
    return std::pair<int, int>(
        int{row[c + 1]} - int{row[c - 1]},
        int{ws.smooth.ptr<std::uint8_t>(r + 1)[c]} - int{ws.smooth.ptr<std::uint8_t>(r - 1)[c]});
  };
  const auto magnitude = [&](int r, int c) {  // eq. 15
    const auto [u, v] = gradient(r, c);
    return std::sqrt(static_cast<double>(u * u + v * v));
  };
  constexpr double kTan22 = 0.41421356237309503;  // tan 22.5°: sector bounds of eq. 16

  ContourResult result;
  for (int tr = 0; tr < tile_rows; ++tr) {
    for (int tc = 0; tc < tile_cols; ++tc) {
      if (active[static_cast<std::size_t>(tr * tile_cols + tc)] == 0) continue;
      // The margin keeps every edge two pixels or more from the image border.
      const int r_end = std::min(rows - 2, (tr + 1) * kTile);
      const int c_end = std::min(cols - 2, (tc + 1) * kTile);
      for (int r = std::max(2, tr * kTile); r < r_end; ++r) {
        const std::uint8_t* row = ws.smooth.ptr<std::uint8_t>(r);
        for (int c = std::max(2, tc * kTile); c < c_end; ++c) {
          // Fully empty or fully occupied surroundings (0 or 255) have no edge nearby.
          if (static_cast<std::uint8_t>(row[c] - 1) >= 254) continue;
          const auto [u, v] = gradient(r, c);
          if (u * u + v * v < threshold_sq) continue;
          // Neighbours along the gradient direction, quantised to 45° sectors.
          int dc = 0;
          int dr = 0;
          const double au = std::abs(u);
          const double av = std::abs(v);
          if (av <= kTan22 * au) {
            dc = 1;
          } else if (au <= kTan22 * av) {
            dr = 1;
          } else {
            dc = 1;
            dr = (u > 0) == (v > 0) ? 1 : -1;
          }
          const double m0 = std::sqrt(au * au + av * av);
          const double before = magnitude(r - dr, c - dc);
          const double after = magnitude(r + dr, c + dc);
          if (!(m0 > before && m0 >= after)) continue;
          // Sub-pixel: the vertex of the parabola through the three magnitudes.
          const double curvature = before - 2.0 * m0 + after;
          const double t =
              curvature < 0.0 ? std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5) : 0.0;
          result.boundary_points_mm.push_back(
              origin + pixel * Eigen::Vector2d(c + 0.5 + t * dc, r + 0.5 + t * dr));
        }
      }
    }
  }

  std::vector<std::vector<cv::Point>> outlines;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(*occupancy, outlines, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  std::size_t dropped = 0;
  std::vector<cv::Point> simplified;
  for (std::size_t i = 0; i < outlines.size(); ++i) {
    cv::approxPolyDP(outlines[i], simplified, params.ring_tolerance_px, true);
    if (simplified.size() < 3 || cv::contourArea(simplified) < params.min_ring_area_px) {
      ++dropped;
      continue;
    }
    Ring ring;
    ring.is_outer = hierarchy[i][3] < 0;
    ring.vertices_mm.reserve(simplified.size());
    for (const cv::Point& q : simplified) {
      ring.vertices_mm.push_back(origin + pixel * Eigen::Vector2d(q.x + 0.5, q.y + 0.5));
    }
    // The outline runs through boundary-pixel centres with the material on its left
    // once oriented; the mask edge lies half a pixel further out.
    if ((signedArea(ring) > 0.0) != ring.is_outer) {
      std::reverse(ring.vertices_mm.begin(), ring.vertices_mm.end());
    }
    offsetRing(ring, 0.5 * pixel);
    result.rings.push_back(std::move(ring));
  }
  const auto outers = static_cast<std::size_t>(std::count_if(
      result.rings.begin(), result.rings.end(), [](const Ring& ring) { return ring.is_outer; }));
  if (outers == 0) {
    throw Error(kStage, "the raster found no closed outline: the face has no area at a " +
                            formatNumber(pixel) + " mm pixel");
  }
  if (outers > 1) {
    result.warnings.push_back(std::to_string(outers) +
                              " separate outer boundaries: gaps split the face or stray points "
                              "lie beside it");
  }
  if (dropped > 0) {
    result.warnings.push_back(std::to_string(dropped) + " outlines under " +
                              formatNumber(params.min_ring_area_px) +
                              " pixels dropped as sampling noise");
  }
  std::ostringstream method;
  method << "raster(pixel=" << pixel << " mm, sigma=" << params.sigma_px << " px)";
  result.method = method.str();
  finishContour(result);
  result.elapsed_ms = watch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
