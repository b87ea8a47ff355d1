#include "api/PlotGapMap.h"

#include "engine/core/Error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace towerscan::api {
namespace {

using Eigen::Vector2d;
using nlohmann::json;

// Viridis in eight steps: perceptually even and readable in grey, dark where N+1 touches.
constexpr std::array<const char*, 8> kSteps = {"#440154", "#46327e", "#365c8d", "#277f8e",
                                               "#1fa187", "#4ac16d", "#a0da39", "#fde725"};
constexpr double kStepCount = static_cast<double>(kSteps.size());
constexpr const char* kInk = "#222222";
constexpr const char* kMuted = "#5f6368";

struct Cell {
  double ix = 0.0;
  double iy = 0.0;
  double gap_mm = 0.0;
  bool has_verdict = false;
};

std::vector<Cell> cells(const json& joint) {
  std::vector<Cell> out;
  for (const json& row : joint.at("gap_map").at("cells")) {
    if (!row.is_array() || row.size() != 7)
      throw engine::Error("plot", "a gap-map cell has 7 columns");
    out.push_back(
        {row[0].get<double>(), row[1].get<double>(), row[4].get<double>(), !row[6].is_null()});
  }
  return out;
}

// The span the colour steps divide: the map's own gaps, widened to 0.01 mm when flat.
struct Range {
  double low_mm = 0.0;
  double high_mm = 0.0;
  [[nodiscard]] double edge(std::size_t i) const {
    return low_mm + (high_mm - low_mm) * static_cast<double>(i) / kStepCount;
  }
  [[nodiscard]] std::size_t step(double gap_mm) const {
    const double t = (gap_mm - low_mm) / (high_mm - low_mm) * kStepCount;
    return static_cast<std::size_t>(std::clamp(std::floor(t), 0.0, kStepCount - 1.0));
  }
};

Range range(const std::vector<Cell>& all) {
  Range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const Cell& c : all) {
    r.low_mm = std::min(r.low_mm, c.gap_mm);
    r.high_mm = std::max(r.high_mm, c.gap_mm);
  }
  if (!(r.high_mm - r.low_mm >= 0.01)) r.high_mm = r.low_mm + 0.01;
  return r;
}

std::string cellPath(const Cell& c, double cell_mm, const PlanToPixels& to_px) {
  const Vector2d a = to_px({c.ix * cell_mm, c.iy * cell_mm});
  const Vector2d b = to_px({(c.ix + 1.0) * cell_mm, (c.iy + 1.0) * cell_mm});
  return concat("M", fixed(std::min(a.x(), b.x()), 1), " ", fixed(std::min(a.y(), b.y()), 1), "h",
                fixed(std::abs(b.x() - a.x()), 1), "v", fixed(std::abs(b.y() - a.y()), 1), "h",
                fixed(-std::abs(b.x() - a.x()), 1), "z");
}

}  // namespace

void gapMapDefs(SvgWriter& svg) {
  svg.open("pattern", {{"id", "gap-hatch"},
                       {"width", "6"},
                       {"height", "6"},
                       {"patternUnits", "userSpaceOnUse"},
                       {"patternTransform", "rotate(45)"}});
  svg.element("rect", {{"width", "6"}, {"height", "6"}, {"fill", "#d0d3d6"}});
  svg.element("line", {{"x1", "0"},
                       {"y1", "0"},
                       {"x2", "0"},
                       {"y2", "6"},
                       {"stroke", "#80868b"},
                       {"stroke-width", "2"}});
  svg.close();
}

void gapMapCells(SvgWriter& svg, const json& joint, const PlanToPixels& to_px) {
  const std::vector<Cell> all = cells(joint);
  if (all.empty()) return;
  const double cell_mm = joint.at("gap_map").at("cell_mm").get<double>();
  const Range r = range(all);
  std::array<std::string, kSteps.size()> paths;
  std::array<std::size_t, kSteps.size()> counts{};
  std::string hatched;
  std::size_t without = 0;
  for (const Cell& c : all) {
    if (!c.has_verdict) {
      hatched += cellPath(c, cell_mm, to_px);
      ++without;
      continue;
    }
    const std::size_t s = r.step(c.gap_mm);
    paths[s] += cellPath(c, cell_mm, to_px);
    ++counts[s];
  }
  svg.open("g", {{"id", "gap-map"}, {"data-cell-mm", fixed(cell_mm, 1)}});
  for (std::size_t s = 0; s < kSteps.size(); ++s) {
    if (paths[s].empty()) continue;
    svg.element("path", {{"id", "gap-step-" + std::to_string(s)},
                         {"d", paths[s]},
                         {"fill", kSteps[s]},
                         {"data-min-mm", fixed(r.edge(s), 3)},
                         {"data-max-mm", fixed(r.edge(s + 1), 3)},
                         {"data-cells", std::to_string(counts[s])}});
  }
  if (!hatched.empty())
    svg.element("path", {{"id", "gap-no-verdict"},
                         {"d", hatched},
                         {"fill", "url(#gap-hatch)"},
                         {"data-cells", std::to_string(without)}});
  svg.close();
}

void gapMapScale(SvgWriter& svg, const json& joint, double x, double y, double width_px) {
  const std::vector<Cell> all = cells(joint);
  const double g = joint.at("contact_gap_mm").get<double>();
  svg.open("g", {{"id", "gap-scale"}});
  if (all.empty()) {
    svg.text(x, y + 10.0, "gap map: no cell of N's face has N+1's steel over it",
             {{"id", "gap-scale-empty"}, {"fill", kMuted}});
    svg.close();
    return;
  }
  const Range r = range(all);
  const double step_px = width_px / kStepCount;
  svg.text(x, y - 8.0, "gap of N+1 above N after seating, per cell, mm",
           {{"id", "gap-scale-title"}, {"fill", kInk}});
  for (std::size_t s = 0; s < kSteps.size(); ++s) {
    svg.element("rect", {{"x", fixed(x + step_px * static_cast<double>(s), 1)},
                         {"y", fixed(y, 1)},
                         {"width", fixed(step_px, 1)},
                         {"height", "12"},
                         {"fill", kSteps[s]}});
  }
  for (std::size_t i = 0; i <= kSteps.size(); i += 2) {
    const double at = x + step_px * static_cast<double>(i);
    svg.element("line", {{"x1", fixed(at, 1)},
                         {"y1", fixed(y + 12.0, 1)},
                         {"x2", fixed(at, 1)},
                         {"y2", fixed(y + 17.0, 1)},
                         {"stroke", kInk}});
    svg.text(at, y + 29.0, fixed(r.edge(i), 2),
             {{"id", "gap-scale-tick-" + std::to_string(i)}, {"text-anchor", "middle"}});
  }
  const bool g_on_scale = g >= r.low_mm && g <= r.high_mm;
  if (g_on_scale) {
    const double at = x + width_px * (g - r.low_mm) / (r.high_mm - r.low_mm);
    svg.element("line", {{"id", "gap-scale-g"},
                         {"x1", fixed(at, 1)},
                         {"y1", fixed(y - 3.0, 1)},
                         {"x2", fixed(at, 1)},
                         {"y2", fixed(y + 15.0, 1)},
                         {"stroke", "#c62828"},
                         {"stroke-width", "2"}});
  }
  const double sx = x + width_px + 24.0;
  svg.element("rect", {{"x", fixed(sx, 1)},
                       {"y", fixed(y, 1)},
                       {"width", "18"},
                       {"height", "12"},
                       {"fill", "url(#gap-hatch)"},
                       {"stroke", kMuted}});
  svg.text(sx + 26.0, y + 11.0,
           concat("no contact verdict (cell uncertainty over g/3 = ", fixed(g / 3.0, 2),
                  " mm, or too few points)"),
           {{"id", "gap-scale-no-verdict"}});
  svg.text(sx, y + 29.0,
           concat("contact threshold g = ", fixed(g, 2), " mm",
                  g_on_scale ? " (red tick)" : " (off the scale)", "; outlines as seated"),
           {{"fill", kMuted}});
  svg.close();
}

}  // namespace towerscan::api
