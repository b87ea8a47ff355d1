#include "engine/core/Error.h"
#include "server/cli/Commands.h"
#include "server/cli/PipelineOptions.h"
#include "server/cli/SvgOutput.h"
#include "server/cli/Validators.h"
#include "service/ReportJson.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace towerscan::server {
namespace {

void printFace(const engine::FaceAnalysis& face) {
  const char* side = face.side == engine::FaceSide::Upper ? "upper" : "lower";
  std::printf("%s face: %zu points, plane normal (%.5f, %.5f, %.5f), rms %.2f mm\n", side,
              face.face_points, face.plane.normal.x(), face.plane.normal.y(), face.plane.normal.z(),
              face.plane.rms_mm);
  std::size_t holes = 0;
  for (const auto& ring : face.rings) holes += ring.is_outer ? 0 : 1;
  std::printf("  contour %s: %zu boundary points, %zu rings (%zu holes), outer length %.1f mm\n",
              face.contour_method.c_str(), face.boundary_points, face.rings.size(), holes,
              face.outer_length_mm);
  std::printf("  section %.1f x %.1f mm, corners by %s:\n", face.length_mm, face.width_mm,
              face.corner_method.c_str());
  for (const engine::CornerName name : engine::kCornerNames) {
    const auto& c = face.corners[static_cast<std::size_t>(name)];
    std::printf("    %-12s (%.2f, %.2f, %.2f) mm  +/- %.2f mm\n",
                std::string(engine::cornerLabel(name)).c_str(), c.position_mm.x(),
                c.position_mm.y(), c.position_mm.z(), c.uncertainty_mm);
  }
}

}  // namespace

void registerAnalyzeCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "analyze", "find both end faces of a segment scan: planes, contours, corners");
  auto scans = std::make_shared<std::vector<std::string>>();
  auto options = std::make_shared<PipelineOptions>();
  auto svg = std::make_shared<std::string>();
  command
      ->add_option("SCAN", *scans,
                   "segment scan (PLY, PCD, XYZ, PTS, CSV, PTX, LAS, E57); several files are the "
                   "stations of one scan, or give one station manifest (.json, docs/API.md)")
      ->required()
      ->check(scanFile());
  addPipelineOptions(*command, *options);
  command
      ->add_option("--svg", *svg,
                   "also draw each end face found (SVG, as GET "
                   "/api/v1/scans/{id}/faces/{face}/plot.svg draws it), to FILE with the face "
                   "inserted: faces.svg gives faces-upper.svg and faces-lower.svg")
      ->check(svgFileName())
      ->type_name("FILE.svg");
  command->callback([scans, options, svg, &app, &exit_code] {
    try {
      const engine::AnalysisParams params = analysisParams(*options);
      const engine::Execution run = execution(*options);
      Progress progress("analyze", verbosity(app));
      const StationsAnalysis read =
          readAndAnalyzeStations(*scans, *options, params, run, progress, "", 0.0, 1.0);
      const engine::ScanAnalysis& analysis = read.analysis;
      std::string scan = (*scans)[0];
      for (std::size_t i = 1; i < scans->size(); ++i) scan += " + " + (*scans)[i];
      progress.finish();
      if (options->json) {
        nlohmann::json doc = service::analysisJson(analysis, params, run);
        if (!read.stations.is_null()) doc["stations"] = read.stations;
        std::cout << doc.dump(2) << "\n";
      } else {
        std::printf("%s: %zu points, %zu kept (%.1f %% removed), axis (%.5f, %.5f, %.5f)\n",
                    scan.c_str(), analysis.input_points, analysis.kept_points,
                    100.0 * analysis.removed_fraction, analysis.axis.x(), analysis.axis.y(),
                    analysis.axis.z());
        for (const auto* face : {&analysis.upper, &analysis.lower}) {
          if (face->has_value()) printFace(**face);
        }
        std::printf("timings:");
        for (const auto& t : analysis.timings)
          std::printf(" %s %.1f ms;", t.stage.c_str(), t.elapsed_ms);
        std::printf("\n");
        for (const auto& w : analysis.warnings) std::printf("warning: %s\n", w.c_str());
        for (const auto* face : {&analysis.upper, &analysis.lower}) {
          if (!face->has_value()) continue;
          for (const auto& w : (*face)->warnings) std::printf("warning: %s\n", w.c_str());
        }
      }
      if (!svg->empty()) {
        for (const auto& path : writeFaceSvgs(*svg, scan, analysis)) {
          if (!options->json) std::printf("picture: %s\n", path.c_str());
        }
      }
      exit_code = kExitOk;
    } catch (const engine::Error& e) {
      std::cerr << "towerscan analyze: " << e.what() << "\n";
      exit_code = exitCodeFor(e);
    }
  });
}

}  // namespace towerscan::server
