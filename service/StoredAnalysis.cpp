#include "service/StoredAnalysis.h"

namespace towerscan::service {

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

}  // namespace towerscan::service
