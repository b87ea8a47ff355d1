#pragma once
/// SVG pictures of an assembly check and of one end face. A check is drawn from its report
/// document (service/ReportJson.h), which the CLI prints and the service stores, and the faces
/// from their analyses, so `towerscan check|analyze --svg` and the plot.svg routes draw the
/// same picture.

#include "engine/pipeline/Analyze.h"

#include <nlohmann/json.hpp>

#include <span>
#include <string>

namespace towerscan::api {

/// The factor the error vectors of a check picture are drawn at: the largest of 1, 2, 5 ×
/// 10^n that draws the largest plan error at most 5 % of the section's longer side; 1
/// when there is no error to see or it is already that large.
[[nodiscard]] double errorExaggeration(double max_plan_error_mm, double section_mm);

/// The picture of one assembly check, in plan: the frame of segment N's upper face (x
/// along the longer side, y across, seen from above), N+1 projected onto it. Both
/// outlines, the four corners of each, the error vectors exaggerated by
/// errorExaggeration() (stated in the picture), each corner's error in mm (red, bold and
/// marked with ✗ beyond the tolerance), a title block and a scale bar in metres.
/// `check` is a checkReportJson() document; the service's checkJson() adds "id",
/// "segments" and "created_at", which the title block then names (else the "scan"
/// fields, the CLI's file paths). `upper_face` and `lower_face` are the faces the check used
/// (N's upper, N+1's lower), whose rings are the outlines; null draws an outline through the
/// four corners. Throws engine::Error("plot", …) on a document of another shape.
[[nodiscard]] std::string checkPlotSvg(const nlohmann::json& check,
                                       const engine::FaceAnalysis* upper_face,
                                       const engine::FaceAnalysis* lower_face);

/// What a face picture's title block names besides the analysis document.
struct FacePlotCaption {
  /// The scan: "tower T1, segment S13, scan 3" (service) or its file path (CLI).
  std::string subject;
  /// The date the title block shows (ISO 8601): the upload (service) or the run (CLI);
  /// empty leaves it out.
  std::string date;
};

/// The picture of one end face in its own plan frame: the sampled face points, every
/// ring (outer and inner), the four corners with their labels, a title block and a scale
/// bar. `sample_xy_mm` holds x, y pairs in the face's plan frame (FaceAnalysis::sample_mm);
/// empty draws no points and says so.
[[nodiscard]] std::string facePlotSvg(const engine::FaceAnalysis& face,
                                      std::span<const float> sample_xy_mm,
                                      const FacePlotCaption& caption);

}  // namespace towerscan::api
