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
/// sampling at λ points per cell, f = (1 − e^−λ)/λ and the spacing is h/√λ.
double spacingFromOccupancy(const std::vector<Eigen::Vector2d>& points, const Box& box,
                            double cell_mm) {
  const Eigen::Vector2d extent = box.max_mm - box.min_mm;
  const auto cols = static_cast<std::size_t>(extent.x() / cell_mm) + 1;
  const auto rows = static_cast<std::size_t>(extent.y() / cell_mm) + 1;
  std::vector<std::uint8_t> seen(cols * rows, 0);
  std::size_t occupied = 0;
  for (const Eigen::Vector2d& p : points) {
    const auto c = std::min(cols - 1, static_cast<std::size_t>((p.x() - box.min_mm.x()) / cell_mm));
    const auto r = std::min(rows - 1, static_cast<std::size_t>((p.y() - box.min_mm.y()) / cell_mm));
    std::uint8_t& cell = seen[r * cols + c];
    occupied += cell == 0 ? 1 : 0;
    cell = 1;
  }
  const double f = static_cast<double>(occupied) / static_cast<double>(points.size());
  double lo = 1.0;  // at most one point per cell: the spacing is at most the cell
  double hi = 1e7;
  for (int i = 0; i < 60; ++i) {
    const double mid = std::sqrt(lo * hi);
    ((1.0 - std::exp(-mid)) / mid > f ? lo : hi) = mid;
  }
  return cell_mm / std::sqrt(std::sqrt(lo * hi));
}

double spacingOf(const std::vector<Eigen::Vector2d>& points, const Box& box) {
  const Eigen::Vector2d extent = box.max_mm - box.min_mm;
  const double area = extent.x() * extent.y();
  if (!(area > 0.0)) throw Error(kStage, "the face has no area: its points are collinear");
  // The bounding-box density overrates the spacing of a thin ring; two passes at twice
  // the previous estimate bring the cells down to the walls' scale.
  double spacing = std::sqrt(area / static_cast<double>(points.size()));
  for (int pass = 0; pass < 2; ++pass) spacing = spacingFromOccupancy(points, box, 2.0 * spacing);
  return spacing;
}

/// Image buffers kept per thread, so repeated faces of similar size do not allocate.
struct Workspace {
  cv::Mat mask;
  cv::Mat closed;
  cv::Mat smooth;
  cv::Mat gu;
  cv::Mat gv;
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
  ws.mask.create(rows, cols, CV_8U);
  ws.mask.setTo(0);
  for (const Eigen::Vector2d& p : plan_points_mm) {
    const Eigen::Vector2d uv = (p - origin) / pixel;
    ws.mask.at<std::uint8_t>(static_cast<int>(uv.y()), static_cast<int>(uv.x())) = 255;
  }
  const cv::Mat* occupancy = &ws.mask;
  if (params.close_px > 0) {
    const int size = 2 * params.close_px + 1;
    cv::morphologyEx(ws.mask, ws.closed, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size)));
    occupancy = &ws.closed;
  }

  // Eqs. 11–14. ksize 1 is the plain [-1 0 1] kernel: twice the central difference.
  const int kernel = 2 * static_cast<int>(std::ceil(3.0 * params.sigma_px)) + 1;
  cv::GaussianBlur(*occupancy, ws.smooth, cv::Size(kernel, kernel), params.sigma_px,
                   params.sigma_px, cv::BORDER_CONSTANT);
  cv::Sobel(ws.smooth, ws.gu, CV_16S, 1, 0, 1);
  cv::Sobel(ws.smooth, ws.gv, CV_16S, 0, 1, 1);

  // A straight edge blurred by σ peaks at 255/(σ√(2π)) per pixel; ×2 for the kernel.
  const double peak = 2.0 * 255.0 / (params.sigma_px * std::sqrt(2.0 * std::numbers::pi));
  const double threshold = params.min_gradient_ratio * peak;
  const int threshold_sq = static_cast<int>(std::ceil(threshold * threshold));
  const auto magnitude = [&](int r, int c) {  // eq. 15
    const double u = ws.gu.at<std::int16_t>(r, c);
    const double v = ws.gv.at<std::int16_t>(r, c);
    return std::sqrt(u * u + v * v);
  };
  constexpr double kTan22 = 0.41421356237309503;  // tan 22.5°: sector bounds of eq. 16

  ContourResult result;
  for (int r = 1; r < rows - 1; ++r) {
    const auto* gu_row = ws.gu.ptr<std::int16_t>(r);
    const auto* gv_row = ws.gv.ptr<std::int16_t>(r);
    for (int c = 1; c < cols - 1; ++c) {
      const int u = gu_row[c];
      const int v = gv_row[c];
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
      const double curvature = before - 2.0 * m0 + after;
      const double t =
          curvature < 0.0 ? std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5) : 0.0;
      result.boundary_points_mm.push_back(
          origin + pixel * Eigen::Vector2d(c + 0.5 + t * dc, r + 0.5 + t * dr));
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
