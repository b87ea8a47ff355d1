#include "server/cli/SvgOutput.h"

#include "api/Plot.h"
#include "engine/core/Error.h"
#include "service/ReportJson.h"

#include <chrono>
#include <ctime>
#include <fstream>
#include <span>

namespace towerscan::server {

std::string utcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

void writeText(const std::filesystem::path& file, const std::string& text, const char* stage) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw engine::Error(stage, "cannot write " + file.string());
}

std::string checkSvg(const nlohmann::json& report, const engine::ScanAnalysis& upper,
                     const engine::ScanAnalysis& lower, const engine::AnalysisParams& params) {
  // Only the faces are drawn, and they do not depend on the execution.
  return api::checkPlotSvg(report, service::analysisJson(upper, params, {}).at("upper"),
                           service::analysisJson(lower, params, {}).at("lower"));
}

void writeCheckSvg(const std::filesystem::path& file, nlohmann::json report,
                   const engine::ScanAnalysis& upper, const engine::ScanAnalysis& lower,
                   const engine::AnalysisParams& params) {
  report["created_at"] = utcNow();
  writeText(file, checkSvg(report, upper, lower, params), "svg");
}

std::filesystem::path faceSvgPath(const std::filesystem::path& file, std::string_view side) {
  std::filesystem::path out = file;
  out.replace_filename(file.stem().string() + "-" + std::string(side) + file.extension().string());
  return out;
}

std::vector<std::filesystem::path> writeFaceSvgs(const std::filesystem::path& file,
                                                 const std::string& scan,
                                                 const engine::ScanAnalysis& analysis,
                                                 const engine::AnalysisParams& params) {
  const nlohmann::json doc = service::analysisJson(analysis, params, {});  // its faces only
  const std::string date = utcNow();
  std::vector<std::filesystem::path> written;
  for (const auto* face : {&analysis.upper, &analysis.lower}) {
    if (!face->has_value()) continue;
    const char* side = (*face)->side == engine::FaceSide::Upper ? "upper" : "lower";
    const auto& sample = (*face)->sample_mm;
    const std::span<const float> xy =
        sample.empty() ? std::span<const float>()
                       : std::span<const float>(sample.front().data(), 2 * sample.size());
    const std::filesystem::path path = faceSvgPath(file, side);
    writeText(path, api::facePlotSvg(doc.at(side), xy, {scan, date}), "svg");
    written.push_back(path);
  }
  return written;
}

}  // namespace towerscan::server
