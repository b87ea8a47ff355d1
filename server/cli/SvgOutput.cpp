#include "server/cli/SvgOutput.h"

#include "api/Plot.h"
#include "api/Text.h"
#include "engine/core/Error.h"

#include <fstream>
#include <span>

namespace towerscan::server {

void writeText(const std::filesystem::path& file, const std::string& text, const char* stage) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw engine::Error(stage, "cannot write " + file.string());
}

std::string checkSvg(const nlohmann::json& report, const engine::ScanAnalysis& upper,
                     const engine::ScanAnalysis& lower) {
  return api::checkPlotSvg(report, upper.upper ? &*upper.upper : nullptr,
                           lower.lower ? &*lower.lower : nullptr);
}

void writeCheckSvg(const std::filesystem::path& file, nlohmann::json report,
                   const engine::ScanAnalysis& upper, const engine::ScanAnalysis& lower) {
  report["created_at"] = api::utcNow();
  writeText(file, checkSvg(report, upper, lower), "svg");
}

std::filesystem::path faceSvgPath(const std::filesystem::path& file, std::string_view side) {
  std::filesystem::path out = file;
  out.replace_filename(file.stem().string() + "-" + std::string(side) + file.extension().string());
  return out;
}

std::vector<std::filesystem::path> writeFaceSvgs(const std::filesystem::path& file,
                                                 const std::string& scan,
                                                 const engine::ScanAnalysis& analysis) {
  const std::string date = api::utcNow();
  std::vector<std::filesystem::path> written;
  for (const auto* face : {&analysis.upper, &analysis.lower}) {
    if (!face->has_value()) continue;
    const char* side = (*face)->side == engine::FaceSide::Upper ? "upper" : "lower";
    const auto& sample = (*face)->sample_mm;
    const std::span<const float> xy =
        sample.empty() ? std::span<const float>()
                       : std::span<const float>(sample.front().data(), 2 * sample.size());
    const std::filesystem::path path = faceSvgPath(file, side);
    writeText(path, api::facePlotSvg(**face, xy, {scan, date}), "svg");
    written.push_back(path);
  }
  return written;
}

}  // namespace towerscan::server
