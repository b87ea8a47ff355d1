#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Error.h"
#include "server/cli/Commands.h"
#include "server/cli/PdfOutput.h"
#include "server/cli/PipelineOptions.h"
#include "server/cli/SvgOutput.h"
#include "server/cli/Validators.h"
#include "service/ReportJson.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace towerscan::server {
namespace {

struct CheckOptions {
  std::string upper_scan;
  std::string lower_scan;
  /// The station files (or one manifest) of each scan.
  std::vector<std::string> upper_files;
  std::vector<std::string> lower_files;
  double tolerance_mm = 10.0;
  std::string mode = "seated";
  std::string rule = "least-squares";
  double gap_mm = 0.5;
  std::string upper_design_x;
  std::string lower_design_x;
  std::string svg;
  std::string pdf;
  std::string project;
  std::string tower;
  PipelineOptions pipeline;
};

/// The face a check needs; a scan that has only the other one was most likely given in the
/// other place, and the message says so.
const engine::FaceAnalysis& requireFace(const engine::ScanAnalysis& analysis,
                                        const std::string& scan, engine::FaceSide side) {
  const bool upper = side == engine::FaceSide::Upper;
  const auto& face = upper ? analysis.upper : analysis.lower;
  if (face) return *face;
  const auto& other = upper ? analysis.lower : analysis.upper;
  std::string message = scan + " has no " + (upper ? "upper" : "lower") + " end face";
  if (other) {
    message += upper ? " (only a lower one): is it segment N+1? swap the two scans"
                     : " (only an upper one): is it segment N? swap the two scans";
  }
  throw engine::Error("faces", message, engine::ErrorKind::NotFound);
}

// "X,Y,Z" as a vector; empty gives none.
std::optional<Eigen::Vector3d> parseDirection(const std::string& text, const char* option) {
  if (text.empty()) return std::nullopt;
  Eigen::Vector3d v;
  char c1 = 0;
  char c2 = 0;
  std::istringstream in(text);
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !in.eof() ||
      !v.allFinite() || !(v.norm() > 0.0)) {
    throw CLI::ValidationError(option,
                               "expected X,Y,Z (three numbers, not all zero), got '" + text + "'");
  }
  return v;
}

/// Shows both scans as required, and the station-file form, instead of CLI11's
/// "UPPER_SCAN... [LOWER_SCAN...]" (LOWER_SCAN is optional to CLI11 only because the files
/// before "--" are sorted out by hand).
class CheckUsage : public CLI::Formatter {
 public:
  std::string make_usage(const CLI::App* /*app*/, std::string name) const override {
    return "Usage: " + name + " [OPTIONS] UPPER_SCAN LOWER_SCAN\n   or: " + name +
           " [OPTIONS] UPPER_FILE... -- LOWER_FILE...\n\n";
  }
};

void printReport(const nlohmann::json& doc) {
  std::printf("upper face of N   (%s): %s\n", doc["upper"]["scan"].get<std::string>().c_str(),
              doc["upper"]["corner_method"].get<std::string>().c_str());
  std::printf("lower face of N+1 (%s): %s\n", doc["lower"]["scan"].get<std::string>().c_str(),
              doc["lower"]["corner_method"].get<std::string>().c_str());
  const auto& placement = doc["placement"];
  const auto& orientation = placement["orientation"];
  std::printf("placement: %s%s%s, turn %.0f deg (%s%s)\n",
              placement["mode"].get<std::string>().c_str(), placement["rule"].is_null() ? "" : ", ",
              placement["rule"].is_null() ? "" : placement["rule"].get<std::string>().c_str(),
              orientation["chosen_deg"].get<double>(),
              orientation["ambiguous"].get<bool>() ? "ambiguous" : "clear",
              orientation["hint_used"].get<bool>() ? ", by the design x hints" : "");
  std::printf("%-12s %10s %9s %9s %9s %12s %12s %9s\n", "corner", "error_mm", "dx_mm", "dy_mm",
              "dz_mm", "in_plane_mm", "residual_mm", "gap_mm");
  for (const auto& pair : doc["pairs"]) {
    const std::string corner = pair["corner"].get<std::string>();
    std::printf(
        "%-12s %10.2f %9.2f %9.2f %9.2f %12.2f %12.2f %9.2f\n", corner.c_str(),
        pair["error_mm"].get<double>(), pair["dx_mm"].get<double>(), pair["dy_mm"].get<double>(),
        pair["dz_mm"].get<double>(), pair["in_plane_mm"].get<double>(),
        doc["best_fit"]["residuals_mm"][corner].get<double>(), pair["gap_mm"].get<double>());
  }
  std::printf("lean %.3f mrad (%.2f mm at N+1's top, %.0f mm up), twist %.4f deg\n",
              placement["lean_mrad"].get<double>(), placement["lean_mm_at_top"].get<double>(),
              placement["lean_height_mm"].get<double>(), placement["twist_deg"].get<double>());
  const auto& joint = doc["joint"];
  if (!joint["contact_ratio"].is_null()) {
    std::printf(
        "contact at gap <= %.2f mm: %.1f %% of %zu cells (%zu without a verdict), wedge %.3f "
        "mrad\n",
        joint["contact_gap_mm"].get<double>(), 100.0 * joint["contact_ratio"].get<double>(),
        joint["cells_with_verdict"].get<std::size_t>(),
        joint["cells_without_verdict"].get<std::size_t>(), joint["wedge_mrad"].get<double>());
  }
  const auto& t = doc["best_fit"]["translation_mm"];
  std::printf("max %.2f mm, min %.2f mm, tolerance %.2f mm: %s\n",
              doc["max_error_mm"].get<double>(), doc["min_error_mm"].get<double>(),
              doc["tolerance_mm"].get<double>(),
              doc["within_tolerance"].get<bool>() ? "WITHIN TOLERANCE" : "OUT OF TOLERANCE");
  std::printf("best fit: rotation %.4f deg, translation (%.2f, %.2f, %.2f) mm, rms %.2f mm\n",
              doc["best_fit"]["rotation_deg"].get<double>(), t[0].get<double>(), t[1].get<double>(),
              t[2].get<double>(), doc["best_fit"]["rms_mm"].get<double>());
  for (const auto& w : doc["warnings"]) std::printf("warning: %s\n", w.get<std::string>().c_str());
}

}  // namespace

void registerCheckCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "check", "assembly errors between segment N's upper face and segment N+1's lower face");
  auto options = std::make_shared<CheckOptions>();
  // CLI11 fills the first list positional with everything, "--" included; the validator
  // turns it away from the upper list once the "--" has been seen (it is kept in
  // remaining()), so the files after it go to LOWER_SCAN.
  struct Split {
    std::vector<std::string> accepted;
    std::size_t replayed = 0;
  };
  auto split = std::make_shared<Split>();
  const auto before_separator = [command, split](std::string& value) {
    const auto rest = command->remaining();
    if (std::find(rest.begin(), rest.end(), "--") == rest.end()) {
      split->accepted.push_back(value);
      return std::string();
    }
    // After parsing, CLI11 validates the stored values again, in order.
    if (split->replayed < split->accepted.size() && split->accepted[split->replayed] == value) {
      ++split->replayed;
      return std::string();
    }
    return std::string("after --");
  };
  command
      ->add_option("UPPER_SCAN", options->upper_files,
                   "scan of segment N (its upper face): one file, a station manifest (.json), or "
                   "several station files ended by --")
      ->required()
      ->check(CLI::Validator(before_separator, "", "before --"));
  command->add_option("LOWER_SCAN", options->lower_files,
                      "required: scan of segment N+1 (its lower face), the same way");
  command->formatter(std::make_shared<CheckUsage>());
  command->validate_positionals();
  command->allow_extras();
  command->add_option("--tolerance-mm", options->tolerance_mm, "largest allowed corner error")
      ->check(atLeast(0, "mm"))
      ->capture_default_str();
  command
      ->add_option("--mode", options->mode,
                   "seated: set N+1's lower face on N's upper face (the scans may be in any "
                   "frames); site: compare as the files lie (one common frame)")
      ->check(CLI::IsMember({"seated", "site"}))
      ->capture_default_str();
  command->add_option("--rule", options->rule, "the crew's in-plane rule when seated")
      ->check(CLI::IsMember({"least-squares", "centroid-long-sides", "minimax"}))
      ->capture_default_str();
  command->add_option("--gap-mm", options->gap_mm, "a gap-map cell is in contact at most this gap")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--upper-design-x", options->upper_design_x,
                   "segment N's design x direction in its scan frame, X,Y,Z: decides the "
                   "corner correspondence when the geometry cannot")
      ->type_name("X,Y,Z");
  command
      ->add_option("--lower-design-x", options->lower_design_x,
                   "segment N+1's design x direction in its scan frame, X,Y,Z")
      ->type_name("X,Y,Z");
  addPipelineOptions(*command, options->pipeline);
  command
      ->add_option("--svg", options->svg,
                   "also write the check's picture to FILE (SVG, as GET "
                   "/api/v1/assembly-checks/{id}/plot.svg draws it)")
      ->check(svgFileName())
      ->type_name("FILE.svg");
  command
      ->add_option("--pdf", options->pdf,
                   "also write the signed report to FILE (PDF, as GET "
                   "/api/v1/assembly-checks/{id}/report.pdf gives it)")
      ->check(pdfFileName())
      ->type_name("FILE.pdf");
  command->add_option("--project", options->project, "the project the --pdf report names");
  command->add_option("--tower", options->tower, "the tower the --pdf report names");
  command->footer(
      "Several station files per scan: towerscan check a1.ptx a2.ptx -- b1.e57 b2.e57 (the "
      "upper scan's stations, --, the lower scan's; options before the --). Exit status: 0 within "
      "tolerance, 3 out of tolerance, 1 failure, 2 usage.");
  command->callback([options, command, &app, &exit_code] {
    for (const auto& extra : command->remaining()) {
      if (extra != "--") throw CLI::ExtrasError({extra});
    }
    if (options->lower_files.empty()) {
      if (options->upper_files.size() != 2) {
        throw CLI::ValidationError("LOWER_SCAN",
                                   "give the upper scan's files, --, then the lower scan's");
      }
      options->lower_files = {options->upper_files[1]};
      options->upper_files.resize(1);
    }
    // Checked here rather than by a validator, which would send a missing upper file to
    // the lower list.
    for (const auto* files : {&options->upper_files, &options->lower_files}) {
      for (const auto& file : *files) {
        const std::string problem = scanFileProblem(file);
        if (!problem.empty()) {
          throw CLI::ValidationError(files == &options->upper_files ? "UPPER_SCAN" : "LOWER_SCAN",
                                     problem);
        }
      }
    }
    const auto join = [](const std::vector<std::string>& files) {
      std::string out = files[0];
      for (std::size_t i = 1; i < files.size(); ++i) out += " + " + files[i];
      return out;
    };
    engine::AssemblyParams assembly;
    assembly.tolerance_mm = options->tolerance_mm;
    assembly.mode =
        options->mode == "site" ? engine::PlacementMode::Site : engine::PlacementMode::Seated;
    assembly.rule = options->rule == "minimax" ? engine::SeatingRule::MinimaxCorners
                    : options->rule == "centroid-long-sides"
                        ? engine::SeatingRule::CentroidLongSides
                        : engine::SeatingRule::LeastSquaresCorners;
    assembly.joint.contact_gap_mm = options->gap_mm;
    engine::AssemblyContext context;
    context.upper_design_x = parseDirection(options->upper_design_x, "--upper-design-x");
    context.lower_design_x = parseDirection(options->lower_design_x, "--lower-design-x");
    options->upper_scan = join(options->upper_files);
    options->lower_scan = join(options->lower_files);
    try {
      const engine::AnalysisParams params = analysisParams(options->pipeline);
      const engine::Execution run = execution(options->pipeline);
      Progress progress("check", verbosity(app));
      const StationsAnalysis upper_read = readAndAnalyzeStations(
          options->upper_files, options->pipeline, params, run, progress, "upper scan", 0.0, 0.5);
      const StationsAnalysis lower_read = readAndAnalyzeStations(
          options->lower_files, options->pipeline, params, run, progress, "lower scan", 0.5, 1.0);
      const engine::ScanAnalysis& upper = upper_read.analysis;
      const engine::ScanAnalysis& lower = lower_read.analysis;
      progress.finish();
      const engine::FaceAnalysis& upper_face =
          requireFace(upper, options->upper_scan, engine::FaceSide::Upper);
      const engine::FaceAnalysis& lower_face =
          requireFace(lower, options->lower_scan, engine::FaceSide::Lower);
      context.next_height_mm = engine::segmentHeightMm(lower);
      const engine::AssemblyReport report =
          engine::checkAssembly(upper_face, lower_face, assembly, context);
      nlohmann::json doc = service::checkReportJson(
          service::scanSummary(options->upper_scan, upper), upper_face,
          service::scanSummary(options->lower_scan, lower), lower_face, report, params, run);
      if (!upper_read.stations.is_null()) doc["upper"]["stations"] = upper_read.stations;
      if (!lower_read.stations.is_null()) doc["lower"]["stations"] = lower_read.stations;
      if (!options->svg.empty()) writeCheckSvg(options->svg, doc, upper, lower);
      if (!options->pdf.empty()) {
        writeCheckPdf(options->pdf, doc, upper, lower, options->upper_files, options->lower_files,
                      options->project, options->tower);
      }
      if (options->pipeline.json) {
        std::cout << doc.dump(2) << "\n";
      } else {
        printReport(doc);
      }
      exit_code = report.within_tolerance ? kExitOk : kExitOutOfTolerance;
    } catch (const engine::Error& e) {
      std::cerr << "towerscan check: " << e.what() << "\n";
      exit_code = exitCodeFor(e);
    }
  });
}

}  // namespace towerscan::server
