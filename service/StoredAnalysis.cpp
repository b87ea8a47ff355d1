#include "service/StoredAnalysis.h"

#include "service/StationsJson.h"

namespace towerscan::service {

std::string storedAnalysisText(const engine::ScanAnalysis& analysis,
                               const engine::AnalysisParams& params,
                               const engine::Execution& execution, const engine::ScanData& read,
                               const engine::StationsScan* stations) {
  nlohmann::json doc = analysisJson(analysis, params, execution);
  doc["read"] = {{"format", engine::formatName(read.format)},
                 {"header_points", read.header_points},
                 {"dropped_nonfinite", read.dropped_nonfinite},
                 {"stations", read.stations},
                 {"elapsed_ms", read.elapsed_ms},
                 {"warnings", read.warnings}};
  if (stations) doc["stations"] = stationsJson(*stations);
  // The file names in it are the client's: never let dump() throw on their bytes.
  return doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

StoredAnalysis parseStoredAnalysis(const std::string& text, storage::Id scan_id) {
  StoredAnalysis out;
  out.document = nlohmann::json::parse(text);
  for (auto [side, face] : {std::pair{"upper", &out.upper}, std::pair{"lower", &out.lower}}) {
    const nlohmann::json& doc = out.document.at(side);
    if (!doc.is_null()) *face = faceFromJson(doc);
  }
  out.summary = scanSummaryFromJson(std::to_string(scan_id), out.document);
  return out;
}

std::optional<StoredAnalysis> loadStoredAnalysis(storage::Store& store, storage::Id scan_id) {
  const auto text = store.analysis(scan_id);
  if (!text) return std::nullopt;
  return parseStoredAnalysis(*text, scan_id);
}

void loadFaceSample(storage::Store& store, storage::Id scan_id, const char* side,
                    engine::FaceAnalysis& face) {
  const auto xy = store.faceSample(scan_id, side);
  if (!xy) return;
  for (std::size_t i = 0; i + 1 < xy->size(); i += 2)
    face.sample_mm.emplace_back((*xy)[i], (*xy)[i + 1]);
}

}  // namespace towerscan::service
