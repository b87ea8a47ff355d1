#include "api/pdf/ReportRoutes.h"

#include "api/HttpSupport.h"
#include "api/PlotRoutes.h"
#include "api/Text.h"

#include <httplib.h>

#include <filesystem>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

namespace towerscan::api {

std::vector<ReportFile> scanFiles(storage::Store& store, storage::Id scan_id,
                                  const std::string& role) {
  const auto scan = store.scan(scan_id);
  if (!scan) return {};
  const std::string of_scan = role + ", scan " + std::to_string(scan_id);
  const auto shown = [](const std::optional<std::string>& original, const std::string& path) {
    return original.value_or(std::filesystem::path(path).filename().string());
  };
  const std::vector<storage::StationFileRow> stations = store.stationFiles(scan_id);
  if (stations.empty())
    return {{of_scan, shown(scan->original_name, scan->file_path), scan->sha256}};
  std::vector<ReportFile> files;
  for (const storage::StationFileRow& s : stations) {
    files.push_back({of_scan + ", station " + std::to_string(s.index),
                     shown(s.original_name, s.path), s.sha256});
  }
  return files;
}

void checkReport(const httplib::Request& req, httplib::Response& res, storage::Store& store) {
  ReportTitle title;
  if (const auto project = param(req, "project")) {
    const std::string problem = nameProblem("project", project);
    if (!problem.empty()) fail(400, problem);
    title.project = *project;
  }
  const auto picture = finishedCheckPicture(req, res, store);
  if (!picture) return;
  const storage::CheckRow& check = picture->check;
  const nlohmann::json& segments = picture->document["segments"];
  for (const char* side : {"upper", "lower"}) {
    if (segments.contains(side)) title.tower = segments[side].value("tower", "");
  }
  title.date = check.finished_at.value_or(check.created_at);
  for (const auto& [id, name, side] : {std::tuple{check.upper_scan, "segment N", "upper"},
                                       std::tuple{check.lower_scan, "segment N+1", "lower"}}) {
    std::string role = name;
    if (segments.contains(side)) role += " (" + segments[side].value("segment", "") + ")";
    for (ReportFile& f : scanFiles(store, id, role)) title.files.push_back(std::move(f));
  }
  const std::string pdf = checkReportPdf(picture->document, title, picture->svg);
  res.status = 200;
  res.set_header("Content-Disposition",
                 "inline; filename=\"assembly-check-" + std::to_string(check.id) + ".pdf\"");
  res.set_content(pdf, kPdfContentType);
}

}  // namespace towerscan::api
