#include "api/pdf/GapMapPicture.h"

#include "api/PlotGapMap.h"
#include "api/Svg.h"
#include "engine/core/Geometry.h"

#include <algorithm>
#include <array>
#include <limits>

namespace towerscan::api {
namespace {

using Eigen::Vector2d;
using nlohmann::json;

constexpr double kWidth = 1100.0;
constexpr double kMargin = 60.0;
constexpr double kMaxPlanHeight = 760.0;
constexpr double kScaleBand = 90.0;

struct Bounds {
  Vector2d low{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vector2d high = -low;
  void add(const Vector2d& p) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
};

}  // namespace

std::string gapMapSvg(const json& check) {
  const json& joint = check.value("joint", json());
  if (!joint.is_object() || !joint.contains("gap_map") ||
      joint["gap_map"].value("cells", json::array()).empty())
    return {};
  const double cell_mm = joint["gap_map"].at("cell_mm").get<double>();
  Bounds box;
  for (const json& row : joint["gap_map"]["cells"]) {
    const Vector2d at(row.at(0).get<double>() * cell_mm, row.at(1).get<double>() * cell_mm);
    box.add(at);
    box.add(at + Vector2d(cell_mm, cell_mm));
  }
  std::array<Vector2d, 4> corners;
  const json& details = check.at("upper").at("corner_details");
  for (const engine::CornerName c : engine::kCornerNames) {
    const json& plan = details.at(std::string(engine::cornerLabel(c))).at("plan_mm");
    corners[static_cast<std::size_t>(c)] = {plan.at(0).get<double>(), plan.at(1).get<double>()};
    box.add(corners[static_cast<std::size_t>(c)]);
  }
  const Vector2d size = (box.high - box.low).cwiseMax(Vector2d(1.0, 1.0));
  const double scale = std::min((kWidth - 2.0 * kMargin) / size.x(), kMaxPlanHeight / size.y());
  const double height = size.y() * scale + 2.0 * kMargin + kScaleBand;
  const double left = (kWidth - size.x() * scale) / 2.0;
  // Seen from above: plan x to the right, y up the page.
  const PlanToPixels to_px = [&](const Vector2d& plan) {
    return Vector2d(left + (plan.x() - box.low.x()) * scale,
                    kMargin + (box.high.y() - plan.y()) * scale);
  };
  SvgWriter svg(kWidth, height, "Gap map");
  svg.open("defs");
  gapMapDefs(svg);
  svg.close();
  svg.text(kMargin, 30.0, "Gap map in the plan frame of N's upper face, seen from above",
           {{"id", "gap-map-title"}, {"font-size", "16"}, {"font-weight", "bold"}});
  gapMapCells(svg, joint, to_px);
  std::string outline;
  for (const Vector2d& corner : corners) {
    const Vector2d p = to_px(corner);
    outline += concat(outline.empty() ? "M" : "L", fixed(p.x(), 1), " ", fixed(p.y(), 1));
  }
  svg.element("path", {{"id", "gap-map-outline"},
                       {"d", outline + "Z"},
                       {"fill", "none"},
                       {"stroke", "#1f4e9c"},
                       {"stroke-width", "1.5"}});
  for (const engine::CornerName c : engine::kCornerNames) {
    const Vector2d p = to_px(corners[static_cast<std::size_t>(c)]);
    const bool top = c == engine::CornerName::TopLeft || c == engine::CornerName::TopRight;
    const bool right = c == engine::CornerName::TopRight || c == engine::CornerName::BottomRight;
    svg.text(p.x(), p.y() + (top ? -8.0 : 20.0), engine::cornerLabel(c),
             {{"text-anchor", right ? "end" : "start"}, {"fill", "#1f4e9c"}});
  }
  gapMapScale(svg, joint, kMargin + 20.0, height - kScaleBand + 40.0, 480.0);
  return svg.finish();
}

}  // namespace towerscan::api
