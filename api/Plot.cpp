#include "api/Plot.h"

#include "api/PlotGapMap.h"
#include "api/Svg.h"
#include "engine/core/Error.h"
#include "engine/core/Geometry.h"
#include "engine/pipeline/Analyze.h"
#include "service/ReportJson.h"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string_view>
#include <vector>

namespace towerscan::api {
namespace {

using Eigen::Vector2d;
using nlohmann::json;
using service::faceFromJson;

constexpr double kWidth = 1100.0;
constexpr double kHeight = 860.0;
constexpr double kMargin = 20.0;
constexpr double kTitleHeight = 130.0;
// The drawing's area.
constexpr double kPlotTop = kMargin + kTitleHeight + 20.0;
constexpr double kPlotBottom = 730.0;
// Room around the section for the corner labels, which sit above and below the corners.
constexpr double kLabelSide = 40.0;
constexpr double kLabelRoom = 56.0;
constexpr double kFooterTop = 756.0;
// A seated check's title block has two more lines (placement, lean), and the picture a band
// below the legend for the gap map's colour scale.
constexpr double kSeatedTitleExtra = 44.0;
constexpr double kGapScaleBand = 70.0;

constexpr const char* kInk = "#222222";
constexpr const char* kMuted = "#5f6368";
constexpr const char* kUpper = "#1f4e9c";
constexpr const char* kLower = "#d9730d";
constexpr const char* kBad = "#c62828";
constexpr const char* kGood = "#2e7d32";

struct Box {
  double min_x = std::numeric_limits<double>::infinity();
  double min_y = std::numeric_limits<double>::infinity();
  double max_x = -std::numeric_limits<double>::infinity();
  double max_y = -std::numeric_limits<double>::infinity();

  void add(const Vector2d& p) {
    if (!p.allFinite()) return;
    min_x = std::min(min_x, p.x());
    min_y = std::min(min_y, p.y());
    max_x = std::max(max_x, p.x());
    max_y = std::max(max_y, p.y());
  }
  [[nodiscard]] bool empty() const { return !(max_x >= min_x && max_y >= min_y); }
};

// Plan millimetres to picture pixels: uniform scale, y up, the box centred in the area.
class PlanView {
 public:
  PlanView(const Box& box, double left, double top, double right, double bottom) {
    const double w = box.empty() ? 1.0 : std::max(box.max_x - box.min_x, 1.0);
    const double h = box.empty() ? 1.0 : std::max(box.max_y - box.min_y, 1.0);
    scale_ = std::min((right - left) / w, (bottom - top) / h);
    centre_plan_ = box.empty()
                       ? Vector2d::Zero()
                       : Vector2d(0.5 * (box.min_x + box.max_x), 0.5 * (box.min_y + box.max_y));
    centre_px_ = {0.5 * (left + right), 0.5 * (top + bottom)};
  }
  [[nodiscard]] Vector2d px(const Vector2d& plan) const {
    return {centre_px_.x() + (plan.x() - centre_plan_.x()) * scale_,
            centre_px_.y() - (plan.y() - centre_plan_.y()) * scale_};
  }
  /// Pixels per millimetre.
  [[nodiscard]] double scale() const { return scale_; }
  [[nodiscard]] const Vector2d& centrePx() const { return centre_px_; }

 private:
  double scale_ = 1.0;
  Vector2d centre_plan_;
  Vector2d centre_px_;
};

std::string point(const Vector2d& p) {
  return fixed(p.x(), 1) + " " + fixed(p.y(), 1);
}

// One closed ring as path data, dropping vertices closer than 0.7 px to the last one kept.
std::string ringPath(const std::vector<Vector2d>& vertices, const PlanView& view) {
  std::string d;
  Vector2d last = Vector2d::Zero();
  for (const Vector2d& v : vertices) {
    const Vector2d p = view.px(v);
    if (!p.allFinite() || (!d.empty() && (p - last).norm() < 0.7)) continue;
    d += concat(d.empty() ? "M" : "L", point(p));
    last = p;
  }
  if (!d.empty()) d += "Z";
  return d;
}

std::string ringsPath(const std::vector<engine::Ring>& rings, const PlanView& view, bool outer) {
  std::string d;
  for (const auto& ring : rings) {
    if (ring.is_outer == outer) d += ringPath(ring.vertices_mm, view);
  }
  return d;
}

// Rings of `face` (its own plan frame), carried by `placement` (its scan frame to the scan
// frame of `to`), in the plan frame `to`; the quadrilateral of its corners when it has none.
std::vector<engine::Ring> outlineIn(const engine::FaceAnalysis& face, const engine::FaceFrame& to,
                                    const Eigen::Matrix4d& placement) {
  const auto place = [&](const Eigen::Vector3d& p) {
    return to.toPlan(placement.topLeftCorner<3, 3>() * p + placement.topRightCorner<3, 1>());
  };
  std::vector<engine::Ring> out;
  for (const auto& ring : face.rings) {
    engine::Ring moved;
    moved.is_outer = ring.is_outer;
    for (const auto& v : ring.vertices_mm) moved.vertices_mm.push_back(place(face.frame.toScan(v)));
    out.push_back(std::move(moved));
  }
  if (out.empty()) {
    engine::Ring quad;
    for (const auto name : engine::kCornerNames)
      quad.vertices_mm.push_back(place(face.corners[static_cast<std::size_t>(name)].position_mm));
    out.push_back(std::move(quad));
  }
  return out;
}

// The placement of a seated check (N+1's scan frame to N's); identity in site mode, whose
// scans share a frame.
Eigen::Matrix4d placementTransform(const json& placement) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  const json& rows = placement.at("transform_4x4");
  if (!rows.is_array() || rows.size() != 4)
    throw engine::Error("plot", "transform_4x4 must be 4 rows of 4");
  for (Eigen::Index r = 0; r < 4; ++r) {
    const json& row = rows.at(static_cast<std::size_t>(r));
    if (!row.is_array() || row.size() != 4)
      throw engine::Error("plot", "transform_4x4 must be 4 rows of 4");
    for (Eigen::Index c = 0; c < 4; ++c)
      t(r, c) = row.at(static_cast<std::size_t>(c)).get<double>();
  }
  return t;
}

// A scale bar in metres of at most 220 px, its left end at (x, y).
void scaleBar(SvgWriter& svg, double x, double y, double px_per_mm) {
  double metres = 0.05;
  for (const double candidate : {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0}) {
    if (candidate * 1000.0 * px_per_mm <= 220.0) metres = candidate;
  }
  const double length = metres * 1000.0 * px_per_mm;
  const std::string label = fixed(metres, metres < 1.0 ? 1 : 0) + " m";
  svg.open("g", {{"id", "scale-bar"}});
  svg.element("rect", {{"x", fixed(x, 1)},
                       {"y", fixed(y, 1)},
                       {"width", fixed(0.5 * length, 1)},
                       {"height", "6"},
                       {"fill", kInk}});
  svg.element("rect", {{"x", fixed(x + 0.5 * length, 1)},
                       {"y", fixed(y, 1)},
                       {"width", fixed(0.5 * length, 1)},
                       {"height", "6"},
                       {"fill", "#ffffff"},
                       {"stroke", kInk}});
  svg.text(x, y + 22.0, "0", {{"text-anchor", "middle"}});
  svg.text(x + length, y + 22.0, label, {{"text-anchor", "middle"}});
  svg.text(x + 0.5 * length, y - 6.0, "scale", {{"text-anchor", "middle"}, {"fill", kMuted}});
  svg.close();
}

// The plan frame's axes as drawn (x to the right, y up), their common origin at (x, y), so
// that no one reads the picture along the scan file's axes.
void axisArrows(SvgWriter& svg, double x, double y) {
  constexpr double kLength = 44.0;
  svg.open("g", {{"id", "axes"}, {"fill", kInk}});
  svg.element("path", {{"d", concat("M", fixed(x + kLength, 1), " ", fixed(y, 1), "H", fixed(x, 1),
                                    "V", fixed(y - kLength, 1))},
                       {"fill", "none"},
                       {"stroke", kInk},
                       {"stroke-width", "1.6"}});
  svg.element("path",
              {{"d", concat("M", fixed(x + kLength + 8.0, 1), " ", fixed(y, 1), "l-9 -4.5v9zM",
                            fixed(x, 1), " ", fixed(y - kLength - 8.0, 1), "l-4.5 9h9z")}});
  svg.text(x + kLength + 12.0, y + 4.0, "x (longer side)", {{"id", "axis-x"}});
  svg.text(x + 8.0, y - kLength - 2.0, "y", {{"id", "axis-y"}});
  svg.close();
}

// Text lines above a top corner or below a bottom one, running inwards, so that they
// stay within the section's width.
struct LabelLine {
  std::string text;
  SvgAttributes attributes;
};

void cornerLabel(SvgWriter& svg, const Vector2d& at, const Vector2d& centre,
                 const std::vector<LabelLine>& lines) {
  const bool left = at.x() < centre.x();
  const bool below = at.y() >= centre.y();
  const double x = at.x() + (left ? -8.0 : 8.0);
  const double n = static_cast<double>(lines.size());
  double y = below ? at.y() + 24.0 : at.y() - 14.0 - 16.0 * (n - 1.0);
  for (const auto& line : lines) {
    SvgAttributes attributes = line.attributes;
    attributes.emplace_back("text-anchor", left ? "start" : "end");
    svg.text(x, y, line.text, attributes);
    y += 16.0;
  }
}

void arrowMarker(SvgWriter& svg, const std::string& id, const char* colour) {
  svg.open("marker", {{"id", id},
                      {"viewBox", "0 0 10 10"},
                      {"refX", "9"},
                      {"refY", "5"},
                      {"markerWidth", "7"},
                      {"markerHeight", "7"},
                      {"orient", "auto"}});
  svg.element("path", {{"d", "M0 0L10 5L0 10Z"}, {"fill", colour}});
  svg.close();
}

void legendLine(SvgWriter& svg, double x, double y, const SvgAttributes& style,
                const std::string& label) {
  SvgAttributes attributes = {{"x1", fixed(x, 1)},
                              {"y1", fixed(y - 4.0, 1)},
                              {"x2", fixed(x + 34.0, 1)},
                              {"y2", fixed(y - 4.0, 1)}};
  attributes.insert(attributes.end(), style.begin(), style.end());
  svg.element("line", attributes);
  svg.text(x + 44.0, y, label);
}

void titleFrame(SvgWriter& svg, double height = kTitleHeight) {
  svg.element("rect", {{"x", fixed(kMargin, 1)},
                       {"y", fixed(kMargin, 1)},
                       {"width", fixed(kWidth - 2.0 * kMargin, 1)},
                       {"height", fixed(height, 1)},
                       {"fill", "#f6f7f9"},
                       {"stroke", kInk}});
}

std::string text(const json& doc, const char* key) {
  return doc.contains(key) && doc.at(key).is_string() ? doc.at(key).get<std::string>()
                                                      : std::string();
}

std::string mm(double value) {
  return fixed(value, 2) + " mm";
}

// "S13 (order 13, scan 3)" from checkJson()'s segments, or the CLI's file path.
std::string segmentName(const json& check, const char* side) {
  const std::string scan = check.at(side).at("scan").get<std::string>();
  if (!check.contains("segments") || !check.at("segments").contains(side)) return scan;
  const json& ref = check.at("segments").at(side);
  std::string name = text(ref, "segment");
  std::string extra;
  if (ref.contains("order") && ref.at("order").is_number_integer())
    extra = concat("order ", std::to_string(ref.at("order").get<long long>()), ", ");
  return name + " (" + extra + "scan " + scan + ")";
}

std::string checkTower(const json& check) {
  if (!check.contains("segments")) return {};
  for (const char* side : {"upper", "lower"}) {
    if (check.at("segments").contains(side)) return text(check.at("segments").at(side), "tower");
  }
  return {};
}

// The seated check's placement and joint, below the fit line: how N+1 was set, its lean and
// twist, and the predicted contact at g.
void seatedTitleLines(SvgWriter& svg, const json& placement, const json& joint) {
  const json& orientation = placement.at("orientation");
  const bool ambiguous = orientation.at("ambiguous").get<bool>();
  const json& margin = orientation.at("margin");
  std::string turn =
      concat("N+1 turned ", fixed(orientation.at("chosen_deg").get<double>(), 0), "° against N");
  if (ambiguous)
    turn += orientation.at("hint_used").get<bool>()
                ? " (AMBIGUOUS within the noise: the orientation hint chose)"
                : " (AMBIGUOUS within the noise)";
  else if (margin.is_number())
    turn += concat(" (clear by ", fixed(margin.get<double>(), 1), " σ)");
  svg.text(kMargin + 12.0, kMargin + 118.0,
           concat("placement: seated, rule ", text(placement, "rule"), " · ", turn),
           {{"id", "title-placement"}, {"fill", ambiguous ? kBad : kInk}});
  svg.text(kMargin + 12.0, kMargin + 140.0,
           concat("lean ", fixed(placement.at("lean_mrad").get<double>(), 3), " mrad (",
                  mm(placement.at("lean_mm_at_top").get<double>()), " at N+1's top, ",
                  fixed(placement.at("lean_height_mm").get<double>(), 0),
                  placement.at("lean_height_measured").get<bool>() ? " mm up" : " mm up, nominal",
                  ") · twist ", fixed(placement.at("twist_deg").get<double>(), 4), "°"),
           {{"id", "title-lean"}, {"fill", kInk}});
  const double g = joint.at("contact_gap_mm").get<double>();
  const json& ratio = joint.at("contact_ratio");
  svg.text(
      kWidth - kMargin - 14.0, kMargin + 140.0,
      ratio.is_number()
          ? concat("contact at gap ≤ ", mm(g), ": ", fixed(100.0 * ratio.get<double>(), 1),
                   " % of ", std::to_string(joint.at("cells_with_verdict").get<long long>()),
                   " cells")
          : concat("contact at gap ≤ ", mm(g), ": no cell has a verdict"),
      {{"id", "contact-ratio"}, {"text-anchor", "end"}, {"font-weight", "bold"}, {"fill", kInk}});
}

}  // namespace

double errorExaggeration(double max_plan_error_mm, double section_mm) {
  if (!(max_plan_error_mm > 0.0) || !(section_mm > 0.0)) return 1.0;
  const double wanted = 0.05 * section_mm / max_plan_error_mm;
  if (!(wanted > 1.0) || !std::isfinite(wanted)) return 1.0;
  const double decade = std::pow(10.0, std::floor(std::log10(wanted)));
  double factor = decade;
  for (const double step : {2.0, 5.0}) {
    if (step * decade <= wanted) factor = step * decade;
  }
  return factor;
}

std::string checkPlotSvg(const json& check, const engine::FaceAnalysis* upper_face,
                         const engine::FaceAnalysis* lower_face) {
  try {
    const engine::FaceAnalysis upper = faceFromJson(check.at("upper"));
    const engine::FaceAnalysis lower = faceFromJson(check.at("lower"));
    const engine::FaceFrame& frame = upper.frame;
    const double tolerance = check.at("tolerance_mm").get<double>();
    const bool within = check.at("within_tolerance").get<bool>();
    // Reports from before seating have no placement: their scans share a frame, as in site.
    const bool seated = check.contains("placement") &&
                        check.at("placement").at("mode").get<std::string>() == "seated";
    const Eigen::Matrix4d placement =
        seated ? placementTransform(check.at("placement")) : Eigen::Matrix4d::Identity();
    const double extra = seated ? kSeatedTitleExtra : 0.0;
    const double plot_top = kPlotTop + extra;
    const double plot_bottom = kPlotBottom + extra;
    const double footer_top = kFooterTop + extra;

    const std::vector<engine::Ring> upper_rings =
        outlineIn(upper_face != nullptr ? *upper_face : upper, frame, Eigen::Matrix4d::Identity());
    const std::vector<engine::Ring> lower_rings =
        outlineIn(lower_face != nullptr ? *lower_face : lower, frame, placement);

    struct CornerDrawing {
      std::string label;
      Vector2d upper_mm;
      Vector2d lower_mm;
      Vector2d delta_mm;  ///< plan part of the error
      double error_mm = 0.0;
      double in_plane_mm = 0.0;
      double gap_mm = 0.0;
      bool bad = false;
    };
    std::array<CornerDrawing, 4> corners;
    double max_plan_error = 0.0;
    for (const json& pair : check.at("pairs")) {
      const std::string label = pair.at("corner").get<std::string>();
      const auto it =
          std::find_if(engine::kCornerNames.begin(), engine::kCornerNames.end(),
                       [&](engine::CornerName c) { return engine::cornerLabel(c) == label; });
      if (it == engine::kCornerNames.end()) throw engine::Error("plot", "unknown corner " + label);
      const auto c = static_cast<std::size_t>(*it);
      const Eigen::Vector3d delta(pair.at("dx_mm").get<double>(), pair.at("dy_mm").get<double>(),
                                  pair.at("dz_mm").get<double>());
      auto& d = corners[c];
      d.label = label;
      d.upper_mm = frame.toPlan(upper.corners[c].position_mm);
      // Seated: N+1's corner as placed, which the pair's delta reaches from N's.
      d.lower_mm = seated ? frame.toPlan(upper.corners[c].position_mm + delta)
                          : frame.toPlan(lower.corners[c].position_mm);
      if (seated) {
        d.in_plane_mm = pair.at("in_plane_mm").get<double>();
        d.gap_mm = pair.at("gap_mm").get<double>();
      }
      d.delta_mm = {delta.dot(frame.x_axis), delta.dot(frame.y_axis)};
      d.error_mm = pair.at("error_mm").get<double>();
      d.bad = d.error_mm > tolerance;
      max_plan_error = std::max(max_plan_error, d.delta_mm.norm());
    }
    for (const auto& d : corners) {
      if (d.label.empty()) throw engine::Error("plot", "the report lacks a corner pair");
    }

    Box box;
    for (const auto* rings : {&upper_rings, &lower_rings}) {
      for (const auto& ring : *rings) {
        for (const auto& v : ring.vertices_mm) box.add(v);
      }
    }
    const double section = std::max(upper.length_mm, upper.width_mm) > 0.0
                               ? std::max(upper.length_mm, upper.width_mm)
                               : std::max(box.max_x - box.min_x, box.max_y - box.min_y);
    const double factor = errorExaggeration(max_plan_error, section);
    for (const auto& d : corners) {
      box.add(d.upper_mm);
      box.add(d.upper_mm + factor * d.delta_mm);
    }
    const PlanView view(box, kMargin + kLabelSide, plot_top + kLabelRoom,
                        kWidth - kMargin - kLabelSide, plot_bottom - kLabelRoom);

    const std::string id = check.contains("id") ? check.at("id").dump() : std::string();
    const std::string tower = checkTower(check);
    const std::string upper_name = segmentName(check, "upper");
    const std::string lower_name = segmentName(check, "lower");
    const std::string heading = concat("Assembly check", id.empty() ? "" : " ", id,
                                       tower.empty() ? "" : " · tower ", tower);
    SvgWriter svg(kWidth, kHeight + extra + (seated ? kGapScaleBand : 0.0),
                  concat(heading, ": ", upper_name, " / ", lower_name));
    svg.open("defs");
    arrowMarker(svg, "arrow", kInk);
    arrowMarker(svg, "arrow-bad", kBad);
    if (seated) gapMapDefs(svg);
    svg.close();

    // Title block.
    titleFrame(svg, kTitleHeight + extra);
    svg.open("g", {{"id", "title-block"}});
    svg.text(kMargin + 12.0, kMargin + 26.0, heading,
             {{"id", "title"}, {"font-size", "20"}, {"font-weight", "bold"}, {"fill", kInk}});
    svg.text(kMargin + 12.0, kMargin + 50.0,
             concat("segment N: ", upper_name, ", upper face  →  segment N+1: ", lower_name,
                    ", lower face"),
             {{"id", "title-segments"}, {"fill", kInk}});
    const std::string date = text(check, "created_at");
    svg.text(kMargin + 12.0, kMargin + 72.0,
             concat(date.empty() ? "" : "date ", date, date.empty() ? "" : " · ", "tolerance ",
                    mm(tolerance), " · max error ", mm(check.at("max_error_mm").get<double>()),
                    " · min error ", mm(check.at("min_error_mm").get<double>())),
             {{"id", "title-figures"}, {"fill", kInk}});
    const json& fit = check.at("best_fit");
    svg.text(kMargin + 12.0, kMargin + 94.0,
             concat("best rigid fit of N+1 onto N: rotation ",
                    fixed(fit.at("rotation_deg").get<double>(), 4), "°, corner residuals rms ",
                    mm(fit.at("rms_mm").get<double>())),
             {{"id", "title-fit"}, {"fill", kInk}});
    if (seated) seatedTitleLines(svg, check.at("placement"), check.at("joint"));
    svg.text(kMargin + 12.0, kMargin + 118.0 + extra,
             seated ? "Plan view from above in the frame of segment N's upper face (x along the "
                      "longer side, y across); N+1 as seated on it."
                    : "Plan view from above in the frame of segment N's upper face (x along the "
                      "longer side, y across); N+1 projected onto it.",
             {{"id", "frame"}, {"font-size", "12"}, {"fill", kMuted}});
    svg.text(kWidth - kMargin - 14.0, kMargin + 30.0,
             within ? "PASS: within tolerance" : "FAIL: out of tolerance ✗",
             {{"id", "verdict"},
              {"text-anchor", "end"},
              {"font-size", "18"},
              {"font-weight", "bold"},
              {"fill", within ? kGood : kBad}});
    svg.text(
        kWidth - kMargin - 14.0, kMargin + 118.0 + extra,
        concat("error vectors × ", fixed(factor, 0), " (outlines true to scale)"),
        {{"id", "exaggeration"}, {"text-anchor", "end"}, {"font-weight", "bold"}, {"fill", kInk}});
    svg.close();

    // Outlines: N filled lightly (holes left open), N+1 dashed on top.
    svg.open("g", {{"id", "outline-upper"}});
    svg.element("path",
                {{"d", ringsPath(upper_rings, view, true) + ringsPath(upper_rings, view, false)},
                 {"fill", "#dfe8f5"},
                 {"fill-rule", "evenodd"},
                 {"stroke", kUpper},
                 {"stroke-width", "1.6"}});
    svg.close();
    if (seated)
      gapMapCells(svg, check.at("joint"), [&](const Vector2d& plan) { return view.px(plan); });
    svg.open("g", {{"id", "outline-lower"}});
    svg.element("path",
                {{"d", ringsPath(lower_rings, view, true) + ringsPath(lower_rings, view, false)},
                 {"fill", "none"},
                 {"stroke", kLower},
                 {"stroke-width", "1.4"},
                 {"stroke-dasharray", "7 4"}});
    svg.close();

    // N+1's corners displaced by the exaggerated errors, joined, so a shift or a twist shows.
    std::string displaced;
    for (const auto& d : corners)
      displaced +=
          concat(displaced.empty() ? "M" : "L", point(view.px(d.upper_mm + factor * d.delta_mm)));
    svg.element("path", {{"id", "corners-exaggerated"},
                         {"d", displaced + "Z"},
                         {"fill", "none"},
                         {"stroke", kLower},
                         {"stroke-width", "1"},
                         {"stroke-dasharray", "2 3"}});

    svg.open("g", {{"id", "corners"}});
    for (const auto& d : corners) {
      const Vector2d at = view.px(d.upper_mm);
      const Vector2d tip = view.px(d.upper_mm + factor * d.delta_mm);
      const Vector2d lower_at = view.px(d.lower_mm);
      svg.element("rect", {{"x", fixed(lower_at.x() - 5.0, 1)},
                           {"y", fixed(lower_at.y() - 5.0, 1)},
                           {"width", "10"},
                           {"height", "10"},
                           {"fill", "none"},
                           {"stroke", kLower},
                           {"stroke-width", "1.5"}});
      svg.element(
          "circle",
          {{"cx", fixed(at.x(), 1)}, {"cy", fixed(at.y(), 1)}, {"r", "4"}, {"fill", kUpper}});
      if ((tip - at).norm() >= 1.0) {
        svg.element("line", {{"id", "vector-" + d.label},
                             {"x1", fixed(at.x(), 1)},
                             {"y1", fixed(at.y(), 1)},
                             {"x2", fixed(tip.x(), 1)},
                             {"y2", fixed(tip.y(), 1)},
                             {"stroke", d.bad ? kBad : kInk},
                             {"stroke-width", d.bad ? "2.6" : "1.6"},
                             {"marker-end", d.bad ? "url(#arrow-bad)" : "url(#arrow)"}});
      }
      const std::string error_text =
          d.bad ? concat("✗ ", mm(d.error_mm), " (over ", mm(tolerance), ")") : mm(d.error_mm);
      SvgAttributes error_style = {{"id", "error-" + d.label}, {"fill", d.bad ? kBad : kInk}};
      if (d.bad) error_style.emplace_back("font-weight", "bold");
      std::vector<LabelLine> lines = {{d.label, {{"id", "corner-" + d.label}, {"fill", kMuted}}},
                                      {error_text, error_style}};
      if (seated)
        lines.push_back({concat("in-plane ", mm(d.in_plane_mm), " · gap ", mm(d.gap_mm)),
                         {{"id", "seated-" + d.label}, {"fill", kInk}}});
      cornerLabel(svg, at, view.centrePx(), lines);
    }
    svg.close();

    // Legend and scale bar.
    svg.open("g", {{"id", "legend"}});
    const double lx = kMargin + 10.0;
    legendLine(svg, lx, footer_top + 14.0, {{"stroke", kUpper}, {"stroke-width", "2"}},
               "segment N, upper face outline (● corners)");
    legendLine(svg, lx, footer_top + 34.0,
               {{"stroke", kLower}, {"stroke-width", "2"}, {"stroke-dasharray", "7 4"}},
               seated ? "segment N+1, lower face outline as seated (□ corners)"
                      : "segment N+1, lower face outline (□ corners)");
    legendLine(svg, lx, footer_top + 54.0,
               {{"stroke", kInk}, {"stroke-width", "1.6"}, {"marker-end", "url(#arrow)"}},
               concat("error vector N → N+1 in plan, × ", fixed(factor, 0),
                      "; the numbers are the full 3-D error"));
    legendLine(svg, lx, footer_top + 74.0,
               {{"stroke", kBad}, {"stroke-width", "2.6"}, {"marker-end", "url(#arrow-bad)"}},
               concat("beyond the tolerance of ", mm(tolerance), ": red, bold, marked ✗"));
    svg.close();
    scaleBar(svg, kWidth - kMargin - 260.0, footer_top + 30.0, view.scale());
    axisArrows(svg, kWidth - kMargin - 420.0, footer_top + 80.0);
    if (seated) gapMapScale(svg, check.at("joint"), kMargin + 34.0, kHeight + extra + 14.0, 320.0);
    return svg.finish();
  } catch (const json::exception& e) {
    throw engine::Error("plot", std::string("not an assembly-check report: ") + e.what());
  }
}

std::string facePlotSvg(const engine::FaceAnalysis& face, std::span<const float> sample_xy_mm,
                        const FacePlotCaption& caption) {
  const std::string side = face.side == engine::FaceSide::Upper ? "upper" : "lower";
  const std::size_t samples = sample_xy_mm.size() / 2;
  const auto sample = [&](std::size_t i) {
    return Vector2d(sample_xy_mm[2 * i], sample_xy_mm[2 * i + 1]);
  };

  Box box;
  for (const auto& ring : face.rings) {
    for (const auto& v : ring.vertices_mm) box.add(v);
  }
  for (const auto& c : face.corners) box.add(c.plan_mm);
  if (face.rings.empty()) {
    for (std::size_t i = 0; i < samples; ++i) box.add(sample(i));
  }
  const PlanView view(box, kMargin + kLabelSide, kPlotTop + kLabelRoom,
                      kWidth - kMargin - kLabelSide, kPlotBottom - kLabelRoom);

  const std::string heading =
      concat(side == "upper" ? "Upper" : "Lower", " end face · ", caption.subject);
  SvgWriter svg(kWidth, kHeight, heading);
  titleFrame(svg);
  svg.open("g", {{"id", "title-block"}});
  svg.text(kMargin + 12.0, kMargin + 26.0, heading,
           {{"id", "title"}, {"font-size", "20"}, {"font-weight", "bold"}, {"fill", kInk}});
  std::size_t holes = 0;
  for (const auto& ring : face.rings) holes += ring.is_outer ? 0 : 1;
  svg.text(
      kMargin + 12.0, kMargin + 50.0,
      concat(caption.date.empty() ? "" : "date ", caption.date, caption.date.empty() ? "" : " · ",
             std::to_string(face.face_points), " face points (",
             samples > 0 ? concat(std::to_string(samples), " drawn, an even sample")
                         : std::string("not stored for this analysis, none drawn"),
             ") · plane rms ", mm(face.plane.rms_mm)),
      {{"id", "title-points"}, {"fill", kInk}});
  svg.text(kMargin + 12.0, kMargin + 72.0,
           concat("contour ", face.contour_method, ": ", std::to_string(face.rings.size()),
                  " rings (", std::to_string(holes), " inner), outer length ",
                  fixed(face.outer_length_mm / 1000.0, 2), " m"),
           {{"id", "title-contour"}, {"fill", kInk}});
  svg.text(kMargin + 12.0, kMargin + 94.0,
           concat("corners by ", face.corner_method, " · section ", fixed(face.length_mm, 1), " × ",
                  fixed(face.width_mm, 1), " mm"),
           {{"id", "title-corners"}, {"fill", kInk}});
  svg.text(kMargin + 12.0, kMargin + 118.0,
           "Plan view from above in this face's own frame (x along the longer side, y across), mm.",
           {{"id", "frame"}, {"font-size", "12"}, {"fill", kMuted}});
  svg.close();

  // Points: one dot per occupied pixel is all the eye can tell apart.
  std::string dots;
  std::vector<bool> taken(static_cast<std::size_t>(kWidth) * static_cast<std::size_t>(kHeight));
  for (std::size_t i = 0; i < samples; ++i) {
    const Vector2d p = view.px(sample(i));
    if (!p.allFinite() || p.x() < 0.0 || p.y() < 0.0 || p.x() >= kWidth || p.y() >= kHeight)
      continue;
    const auto cell = static_cast<std::size_t>(p.y()) * static_cast<std::size_t>(kWidth) +
                      static_cast<std::size_t>(p.x());
    if (taken[cell]) continue;
    taken[cell] = true;
    dots += concat("M", fixed(std::floor(p.x()) + 0.5, 1), " ", fixed(std::floor(p.y()) + 0.5, 1),
                   "h0");
  }
  svg.element("path", {{"id", "points"},
                       {"d", dots},
                       {"stroke", "#80868b"},
                       {"stroke-width", "2"},
                       {"stroke-linecap", "round"}});
  svg.element("path", {{"id", "rings-inner"},
                       {"d", ringsPath(face.rings, view, false)},
                       {"fill", "none"},
                       {"stroke", kLower},
                       {"stroke-width", "1.2"}});
  svg.element("path", {{"id", "rings-outer"},
                       {"d", ringsPath(face.rings, view, true)},
                       {"fill", "none"},
                       {"stroke", kUpper},
                       {"stroke-width", "1.8"}});

  Vector2d centre = Vector2d::Zero();
  for (const auto& c : face.corners) centre += 0.25 * view.px(c.plan_mm);
  svg.open("g", {{"id", "corners"}});
  for (const auto name : engine::kCornerNames) {
    const auto& c = face.corners[static_cast<std::size_t>(name)];
    const std::string label(engine::cornerLabel(name));
    const Vector2d at = view.px(c.plan_mm);
    svg.element("rect", {{"x", fixed(at.x() - 4.5, 1)},
                         {"y", fixed(at.y() - 4.5, 1)},
                         {"width", "9"},
                         {"height", "9"},
                         {"fill", kInk}});
    cornerLabel(svg, at, centre,
                {{label, {{"id", "corner-" + label}, {"font-weight", "bold"}, {"fill", kInk}}},
                 {concat("(", fixed(c.plan_mm.x(), 1), ", ", fixed(c.plan_mm.y(), 1), ") mm ± ",
                         fixed(c.uncertainty_mm, 2)),
                  {{"fill", kMuted}}}});
  }
  svg.close();

  svg.open("g", {{"id", "legend"}});
  const double lx = kMargin + 10.0;
  legendLine(svg, lx, kFooterTop + 14.0,
             {{"stroke", "#80868b"},
              {"stroke-width", "3"},
              {"stroke-dasharray", "1 5"},
              {"stroke-linecap", "round"}},
             "face points (sampled)");
  legendLine(svg, lx, kFooterTop + 34.0, {{"stroke", kUpper}, {"stroke-width", "2"}},
             "outer contour");
  legendLine(svg, lx, kFooterTop + 54.0, {{"stroke", kLower}, {"stroke-width", "1.2"}},
             "inner contours (cells, openings)");
  svg.text(lx + 44.0, kFooterTop + 74.0, "■ outer section corners, plan mm ± 1-sigma");
  svg.close();
  scaleBar(svg, kWidth - kMargin - 260.0, kFooterTop + 30.0, view.scale());
  axisArrows(svg, kWidth - kMargin - 420.0, kFooterTop + 80.0);
  return svg.finish();
}

}  // namespace towerscan::api
