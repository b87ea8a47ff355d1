// The cost of the signed PDF report of one assembly check (docs/PERFORMANCE.md, "Signed
// report"): a synthetic pair analysed and seated once, then its report drawn REPEATS times
// as the report.pdf route draws it (check picture, then cairo and librsvg), in CPU time of
// this process and wall time; then the same for a pair with dense end faces, whose gap map
// has many more cells. Usage: report_pdf_bench [POINTS=1000000] [REPEATS=5] [THREADS=2]
#include "api/Plot.h"
#include "api/pdf/ReportPdf.h"
#include "bench/support/DenseFaces.h"
#include "engine/assembly/AssemblyCheck.h"
#include "engine/core/Statistics.h"
#include "engine/core/Stopwatch.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"
#include "service/ReportJson.h"

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace {

using namespace towerscan;
using nlohmann::json;

void reportCase(const char* name, engine::SynthPair pair, int repeats, int threads) {
  engine::Execution run;
  run.threads = threads;
  const engine::AnalysisParams params;
  const engine::ScanAnalysis upper = engine::analyzeScan(pair.upper.cloud, params, run);
  const engine::ScanAnalysis lower = engine::analyzeScan(pair.lower.cloud, params, run);
  if (!upper.upper || !lower.lower) {
    std::printf("%s: a face was not found\n", name);
    return;
  }
  const engine::AssemblyReport report = engine::checkAssembly(*upper.upper, *lower.lower, {});
  json doc = service::checkReportJson(service::scanSummary("upper.ply", upper), *upper.upper,
                                      service::scanSummary("lower.ply", lower), *lower.lower,
                                      report, params, run);
  doc["created_at"] = "2026-12-22T07:00:00Z";
  const api::ReportTitle title{"bench",
                               "T1",
                               "2026-12-22T07:00:00Z",
                               {{"segment N", "upper.ply", std::string(64, 'a')},
                                {"segment N+1", "lower.ply", std::string(64, 'b')}},
                               nullptr};
  std::vector<double> cpu_ms;
  std::vector<double> wall_ms;
  std::size_t bytes = 0;
  for (int i = 0; i < repeats; ++i) {
    const std::clock_t cpu = std::clock();
    const engine::Stopwatch wall;
    const std::string svg = api::checkPlotSvg(doc, &*upper.upper, &*lower.lower);
    bytes = api::checkReportPdf(doc, title, svg).size();
    wall_ms.push_back(wall.elapsedMs());
    cpu_ms.push_back(1000.0 * static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC);
  }
  std::printf(
      "%s: %zu gap-map cells, PDF %zu bytes; per report (median of %d): CPU %.0f ms, wall %.0f "
      "ms (max CPU %.0f ms)\n",
      name, doc["joint"]["gap_map"]["cells"].size(), bytes, repeats, engine::median(cpu_ms),
      engine::median(wall_ms), *std::max_element(cpu_ms.begin(), cpu_ms.end()));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  engine::SynthParams synth;
  synth.points = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 1'000'000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  synth.seed = 1;
  synth.threads = threads;
  reportCase("default pair", engine::synthesizePair(synth), repeats, threads);
  engine::SynthPair dense = engine::synthesizePair(synth);
  bench::densifyPair(dense, 0.3, 7);
  reportCase("dense faces", std::move(dense), repeats, threads);
  return 0;
}
