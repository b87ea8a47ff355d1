// `towerscan erect SCAN1 SCAN2 …`: the virtual erection of a tower from its segment scans,
// bottom first (issue 18). A scan whose analysis fails is a missing segment: the chain
// breaks there and the document says so.
#include "api/ErectionJson.h"
#include "engine/assembly/Erection.h"
#include "engine/assembly/ErectionCorrections.h"
#include "engine/core/Error.h"
#include "server/cli/Commands.h"
#include "server/cli/Console.h"
#include "server/cli/PdfOutput.h"
#include "server/cli/PipelineOptions.h"
#include "server/cli/Validators.h"
#include "service/ReportJson.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace towerscan::server {
namespace {

struct ErectOptions {
  std::vector<std::string> scans;
  std::string tower = "tower";
  double verticality_ratio = 4000.0;
  std::optional<double> verticality_mm;
  double corner_step_mm = 3.0;
  double min_contact_ratio = 0.5;
  double max_shim_mm = 6.0;
  double shim_resolution_mm = 0.1;
  double gap_mm = 0.5;
  std::vector<std::string> design_x;
  std::string pdf;
  std::string project;
  PipelineOptions pipeline;
};

Eigen::Vector3d parseDirection(const std::string& text) {
  Eigen::Vector3d v;
  char c1 = 0;
  char c2 = 0;
  std::istringstream in(text);
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !in.eof() ||
      !v.allFinite() || !(v.norm() > 0.0)) {
    throw CLI::ValidationError("--design-x",
                               "expected X,Y,Z (three numbers, not all zero), got '" + text + "'");
  }
  return v;
}

std::string num(const nlohmann::json& v, const char* format) {
  if (v.is_null()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v.get<double>());
  return buf;
}

std::string verdict(const nlohmann::json& v) {
  return v.is_null() ? "?" : (v.get<bool>() ? "pass" : "FAIL");
}

void printErection(const nlohmann::json& doc) {
  std::printf("tower %s, %zu segments, verticality %s\n", doc["tower"].get<std::string>().c_str(),
              doc["segments"].size(), doc["tolerances"]["verticality"].get<std::string>().c_str());
  std::printf("%-24s %10s %18s %10s %10s %9s %8s %6s\n", "joint", "height_mm", "axis_offset_mm",
              "lean_mrad", "joint_mrad", "step_mm", "contact", "");
  for (const auto& j : doc["joints"]) {
    const std::string name =
        j["lower_segment"].get<std::string>() + "/" + j["upper_segment"].get<std::string>();
    const auto& o = j["axis_offset_mm"];
    const std::string offset = o.is_null() ? "-" : num(o[0], "%.2f") + ", " + num(o[1], "%.2f");
    std::printf("%-24s %10s %18s %10s %10s %9s %8s %6s\n", name.c_str(),
                num(j["height_mm"], "%.0f").c_str(), offset.c_str(),
                num(j["lean_mrad"], "%.3f").c_str(), num(j["joint_lean_mrad"], "%.3f").c_str(),
                num(j["max_corner_step_mm"], "%.2f").c_str(),
                num(j["contact_ratio"], "%.2f").c_str(), verdict(j["pass"]).c_str());
    if (!j["broken"].is_null())
      std::printf("  chain broken: %s\n", j["broken"].get<std::string>().c_str());
  }
  const auto& top = doc["top"];
  if (top.is_null()) {
    std::printf("top: unknown\n");
  } else {
    std::printf("top at %.0f mm: axis offset (%.2f, %.2f) mm, limit %.2f mm, lean %.3f mrad: %s\n",
                top["height_mm"].get<double>(), top["axis_offset_mm"][0].get<double>(),
                top["axis_offset_mm"][1].get<double>(), top["verticality_limit_mm"].get<double>(),
                top["lean_mrad"].get<double>(), verdict(top["vertical_pass"]).c_str());
  }
  for (const auto& c : doc["corrections"]) {
    const auto& s = c["method"] == "shims" ? c["shims_mm"] : c["machining_mm"];
    std::printf("correct %s/%s by %s (bl %.1f, br %.1f, tr %.1f, tl %.1f mm): %s\n",
                c["lower_segment"].get<std::string>().c_str(),
                c["upper_segment"].get<std::string>().c_str(),
                c["method"].get<std::string>().c_str(), s["bottom_left"].get<double>(),
                s["bottom_right"].get<double>(), s["top_right"].get<double>(),
                s["top_left"].get<double>(), c["reason"].get<std::string>().c_str());
  }
  const auto& after = doc["after_corrections"];
  if (!doc["corrections"].empty() && !after["top"].is_null()) {
    std::printf("after the corrections: top offset (%.2f, %.2f) mm: %s\n",
                after["top"]["axis_offset_mm"][0].get<double>(),
                after["top"]["axis_offset_mm"][1].get<double>(),
                after["pass"].get<bool>() ? "PASS" : "FAIL");
  }
  std::printf("tower: %s\n", doc["pass"].get<bool>() ? "PASS" : "FAIL");
  for (const auto& w : doc["warnings"]) std::printf("warning: %s\n", w.get<std::string>().c_str());
  for (const auto& w : after["warnings"])
    std::printf("warning: %s\n", w.get<std::string>().c_str());
}

}  // namespace

void registerErectCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "erect",
      "virtual erection of a tower: its segment scans stacked bottom first, each seated "
      "on the one below, with verticality, corrections and verdicts");
  auto options = std::make_shared<ErectOptions>();
  command->add_option("SCANS", options->scans, "segment scans, bottom first (at least two)")
      ->required()
      ->check(scanFile());
  command->add_option("--tower", options->tower, "the tower's name in the report")
      ->capture_default_str();
  command
      ->add_option("--verticality-ratio", options->verticality_ratio,
                   "verticality H/n: the axis may be off by the height so far over n")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--verticality-mm", options->verticality_mm,
                   "a fixed verticality bound instead of H/n, mm")
      ->check(atLeast(0, "mm"));
  command
      ->add_option("--corner-step-mm", options->corner_step_mm,
                   "largest in-plane step between mating corners")
      ->check(atLeast(0, "mm"))
      ->capture_default_str();
  command
      ->add_option("--min-contact", options->min_contact_ratio,
                   "smallest share of a joint's gap cells in contact")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command
      ->add_option("--max-shim-mm", options->max_shim_mm,
                   "thickest shim a joint may take; more re-machines the face")
      ->check(atLeast(0, "mm"))
      ->capture_default_str();
  command
      ->add_option("--shim-resolution-mm", options->shim_resolution_mm,
                   "shims and machining depths to this step")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--gap-mm", options->gap_mm, "a gap-map cell is in contact at most this gap")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--design-x", options->design_x,
                   "each scan's design x direction in its frame, X,Y,Z, once per scan in order: "
                   "decides the corner correspondence of a symmetric section")
      ->type_name("X,Y,Z");
  command->add_option("--pdf", options->pdf, "also write the signed erection report to FILE (PDF)")
      ->check(pdfFileName())
      ->type_name("FILE.pdf");
  command->add_option("--project", options->project, "the project the --pdf report names");
  addPipelineOptions(*command, options->pipeline);
  command->footer(
      "The tower frame is the bottom segment's lower face standing level (docs/METHODS.md, "
      "\"Erection\"). Exit status: 0 the tower passes, 3 it does not, 1 failure, 2 usage.");
  command->callback([options, &app, &exit_code] {
    const ErectOptions& o = *options;
    if (o.scans.size() < 2) throw CLI::ValidationError("SCANS", "a tower needs at least two scans");
    if (!o.design_x.empty() && o.design_x.size() != o.scans.size()) {
      throw CLI::ValidationError(
          "--design-x",
          "give it once per scan (" + std::to_string(o.scans.size()) + "), or not at all");
    }
    std::vector<std::optional<Eigen::Vector3d>> design_x(o.scans.size());
    for (std::size_t i = 0; i < o.design_x.size(); ++i) design_x[i] = parseDirection(o.design_x[i]);
    try {
      const engine::AnalysisParams params = analysisParams(o.pipeline);
      const engine::Execution run = execution(o.pipeline);
      Progress progress("erect", verbosity(app));
      std::vector<engine::ScanAnalysis> analyses(o.scans.size());
      std::vector<engine::ErectionSegment> segments(o.scans.size());
      const double n = static_cast<double>(o.scans.size());
      for (std::size_t i = 0; i < o.scans.size(); ++i) {
        engine::ErectionSegment& s = segments[i];
        s.name = o.scans[i];
        s.order = static_cast<long>(i + 1);
        s.design_x = design_x[i];
        try {
          analyses[i] =
              readAndAnalyzeStations({o.scans[i]}, o.pipeline, params, run, progress, o.scans[i],
                                     static_cast<double>(i) / n, static_cast<double>(i + 1) / n)
                  .analysis;
          s.analysis = &analyses[i];
        } catch (const engine::Error& e) {
          s.problem = e.what();
        }
      }
      progress.finish();
      engine::ErectionParams erection_params;
      erection_params.tolerances.verticality_ratio = o.verticality_ratio;
      erection_params.tolerances.verticality_mm = o.verticality_mm;
      erection_params.tolerances.corner_step_mm = o.corner_step_mm;
      erection_params.tolerances.min_contact_ratio = o.min_contact_ratio;
      erection_params.assembly.joint.contact_gap_mm = o.gap_mm;
      engine::CorrectionParams correction_params;
      correction_params.max_shim_mm = o.max_shim_mm;
      correction_params.shim_resolution_mm = o.shim_resolution_mm;
      const engine::ErectionResult erection = engine::erectTower(segments, erection_params);
      const engine::CorrectionResult corrections =
          engine::correctTower(segments, erection, correction_params);
      const nlohmann::json doc =
          api::erectionJson(o.tower, segments, erection, corrections, correction_params);
      if (!o.pdf.empty())
        writeErectionPdf(o.pdf, doc, o.scans, service::methodJson(params, run), o.project);
      if (o.pipeline.json) {
        std::cout << doc.dump(2) << "\n";
      } else {
        printErection(doc);
      }
      exit_code = erection.pass ? kExitOk : kExitOutOfTolerance;
    } catch (const engine::Error& e) {
      std::cerr << "towerscan erect: " << e.what() << "\n";
      exit_code = exitCodeFor(e);
    }
  });
}

}  // namespace towerscan::server
