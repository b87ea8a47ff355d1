#include "server/cli/PdfOutput.h"

#include "api/Text.h"
#include "api/pdf/ReportPdf.h"
#include "engine/core/Error.h"
#include "server/cli/SvgOutput.h"
#include "storage/Sha256.h"

#include <array>
#include <fstream>

namespace towerscan::server {
namespace {

void addFiles(api::ReportTitle& title, const std::vector<std::string>& files,
              const std::string& role) {
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string station =
        files.size() > 1 ? ", station " + std::to_string(i + 1) : std::string();
    title.files.push_back({role + station, files[i], fileSha256(files[i])});
  }
}

}  // namespace

std::string fileSha256(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw engine::Error("pdf", "cannot read " + file.string());
  storage::Sha256 hash;
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), buffer.size());
    hash.update(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (!in.eof()) throw engine::Error("pdf", "cannot read " + file.string());
  return hash.hexDigest();
}

void writeCheckPdf(const std::filesystem::path& file, nlohmann::json report,
                   const engine::ScanAnalysis& upper, const engine::ScanAnalysis& lower,
                   const std::vector<std::string>& upper_files,
                   const std::vector<std::string>& lower_files, const std::string& project,
                   const std::string& tower) {
  report["created_at"] = api::utcNow();
  api::ReportTitle title;
  title.project = project;
  title.tower = tower;
  title.date = report["created_at"].get<std::string>();
  addFiles(title, upper_files, "segment N");
  addFiles(title, lower_files, "segment N+1");
  writeText(file, api::checkReportPdf(report, title, checkSvg(report, upper, lower)), "pdf");
}

void writeErectionPdf(const std::filesystem::path& file, const nlohmann::json& erection,
                      const std::vector<std::string>& scans, const nlohmann::json& method,
                      const std::string& project) {
  api::ReportTitle title;
  title.project = project;
  title.tower = erection.value("tower", "");
  title.date = api::utcNow();
  title.method = method;
  for (std::size_t i = 0; i < scans.size(); ++i)
    title.files.push_back({"segment " + std::to_string(i + 1), scans[i], fileSha256(scans[i])});
  writeText(file, api::erectionReportPdf(erection, title, {}), "pdf");
}

}  // namespace towerscan::server
