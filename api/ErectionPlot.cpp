#include "api/ErectionPlot.h"

#include "api/Svg.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace towerscan::api {
namespace {

constexpr double kViewW = 300.0;  // px of one view's plot area
constexpr double kPlotH = 480.0;
constexpr double kLeft = 60.0;
constexpr double kTop = 60.0;
constexpr double kGap = 90.0;

struct Mark {
  double height_mm = 0.0;
  Eigen::Vector2d offset_mm = Eigen::Vector2d::Zero();
  std::optional<bool> pass;  ///< none: the verdict is unknown
  std::string label;
};

std::string colour(const std::optional<bool>& pass) {
  return !pass ? "#888888" : *pass ? "#1a7f37" : "#cf222e";
}

}  // namespace

std::string erectionSvg(const std::string& tower,
                        const std::vector<engine::ErectionSegment>& segments,
                        const engine::ErectionResult& erection) {
  // The placed axis points bottom to top: the tower frame's origin, each joint, the top.
  std::vector<Mark> marks{{0.0, Eigen::Vector2d::Zero(), true, segments.front().name}};
  std::optional<std::string> broken;
  for (const auto& j : erection.joints) {
    if (!j.at) {
      if (!broken) {
        broken = concat("chain broken between ", segments[j.lower].name, " and ",
                        segments[j.upper].name);
      }
      break;
    }
    marks.push_back({j.at->height_mm, j.at->axis_offset_mm, j.pass,
                     concat(segments[j.lower].name, "/", segments[j.upper].name)});
  }
  if (erection.top && !broken) {
    marks.push_back({erection.top->point.height_mm, erection.top->point.axis_offset_mm,
                     erection.top->point.vertical_pass, "top"});
  }
  double top_mm = 1.0;
  double span_mm = 1.0;
  for (const auto& m : marks) {
    top_mm = std::max(top_mm, m.height_mm);
    span_mm = std::max(span_mm, m.offset_mm.cwiseAbs().maxCoeff());
  }
  const auto& tol = erection.tolerances;
  span_mm = 1.1 * std::max(span_mm, tol.verticalityLimitMm(top_mm));
  const double width = 2.0 * kLeft + 2.0 * kViewW + kGap;
  SvgWriter svg(width, kPlotH + kTop + 70.0, concat("erection of tower ", tower));
  svg.text(kLeft, 24.0, concat("Tower ", tower, ": axis offset against height"),
           {{"font-size", "15"}, {"font-family", "sans-serif"}});
  svg.text(kLeft, 42.0,
           concat("funnel: ",
                  tol.verticality_mm ? concat(fixed(*tol.verticality_mm, 1), " mm")
                                     : concat("H/", fixed(tol.verticality_ratio, 0)),
                  "; offsets exaggerated (±", fixed(span_mm, 1), " mm across a view)",
                  broken ? concat("; ", *broken) : std::string()),
           {{"font-size", "11"}, {"font-family", "sans-serif"}});
  for (int view = 0; view < 2; ++view) {
    const double x0 = kLeft + view * (kViewW + kGap);
    const auto px = [&](double offset_mm) {
      return x0 + 0.5 * kViewW * (1.0 + offset_mm / span_mm);
    };
    const auto py = [&](double height_mm) { return kTop + kPlotH * (1.0 - height_mm / top_mm); };
    svg.element("rect", {{"x", fixed(x0, 1)},
                         {"y", fixed(kTop, 1)},
                         {"width", fixed(kViewW, 1)},
                         {"height", fixed(kPlotH, 1)},
                         {"fill", "none"},
                         {"stroke", "#cccccc"}});
    svg.element("line", {{"x1", fixed(px(0.0), 1)},
                         {"y1", fixed(py(0.0), 1)},
                         {"x2", fixed(px(0.0), 1)},
                         {"y2", fixed(py(top_mm), 1)},
                         {"stroke", "#555555"},
                         {"stroke-dasharray", "4 3"}});
    for (const double side : {-1.0, 1.0}) {
      svg.element("line", {{"x1", fixed(px(side * tol.verticalityLimitMm(0.0)), 1)},
                           {"y1", fixed(py(0.0), 1)},
                           {"x2", fixed(px(side * tol.verticalityLimitMm(top_mm)), 1)},
                           {"y2", fixed(py(top_mm), 1)},
                           {"stroke", "#d4a72c"},
                           {"class", "funnel"}});
    }
    std::string points;
    for (const auto& m : marks) {
      points += concat(fixed(px(m.offset_mm[view]), 1), ",", fixed(py(m.height_mm), 1), " ");
    }
    svg.element("polyline",
                {{"points", points}, {"fill", "none"}, {"stroke", "#0969da"}, {"class", "axis"}});
    for (const auto& m : marks) {
      svg.element("circle", {{"cx", fixed(px(m.offset_mm[view]), 1)},
                             {"cy", fixed(py(m.height_mm), 1)},
                             {"r", "3.5"},
                             {"fill", colour(m.pass)},
                             {"class", "joint"},
                             {"data-label", m.label}});
    }
    const SvgAttributes small = {{"font-size", "11"}, {"font-family", "sans-serif"}};
    svg.text(x0, kTop + kPlotH + 18.0, concat("-", fixed(span_mm, 1), " mm"), small);
    svg.text(x0 + kViewW - 50.0, kTop + kPlotH + 18.0, concat("+", fixed(span_mm, 1), " mm"),
             small);
    svg.text(x0 + 0.5 * kViewW - 40.0, kTop + kPlotH + 36.0,
             view == 0 ? "offset along x (mm)" : "offset along y (mm)", small);
    svg.text(x0 - 50.0, kTop + 10.0, concat(fixed(top_mm / 1000.0, 1), " m"), small);
    svg.text(x0 - 50.0, kTop + kPlotH, "0 m", small);
  }
  return svg.finish();
}

}  // namespace towerscan::api
