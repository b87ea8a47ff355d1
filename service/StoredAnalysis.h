#pragma once
/// A scan's stored analysis, read once into its parts: the face_analyses column holds the
/// report document of analysisJson() with the job's "read" (and "stations") blocks.

#include "engine/io/ScanReader.h"
#include "engine/pipeline/Analyze.h"
#include "engine/registration/Stations.h"
#include "service/ReportJson.h"
#include "storage/Store.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace towerscan::service {

struct StoredAnalysis {
  /// The document as stored: GET /scans/{id}/analysis and the pictures show it.
  nlohmann::json document;
  /// The faces rebuilt from it (without their picture samples, which are stored apart).
  std::optional<engine::FaceAnalysis> upper;
  std::optional<engine::FaceAnalysis> lower;
  /// Its timings and the scan's own warnings; `scan` is the scan id.
  ScanSummary summary;

  /// `upper` or `lower` by name.
  [[nodiscard]] const std::optional<engine::FaceAnalysis>& face(std::string_view side) const {
    return side == "upper" ? upper : lower;
  }
};

/// The stored document of a job's analysis: analysisJson() with the read's "read" block and,
/// for a multi-station scan, its "stations" section (`stations` null for one file).
[[nodiscard]] std::string storedAnalysisText(const engine::ScanAnalysis& analysis,
                                             const engine::AnalysisParams& params,
                                             const engine::Execution& execution,
                                             const engine::ScanData& read,
                                             const engine::StationsScan* stations);

/// Parses the stored document of scan `scan_id`. Throws engine::Error("report", ...) or a
/// nlohmann::json exception when it is not one.
[[nodiscard]] StoredAnalysis parseStoredAnalysis(const std::string& text, storage::Id scan_id);

/// The scan's stored analysis; nullopt while it is not analysed.
[[nodiscard]] std::optional<StoredAnalysis> loadStoredAnalysis(storage::Store& store,
                                                               storage::Id scan_id);

/// Adds the scan's stored picture sample of `side` ("upper", "lower") to `face`: the
/// seating's correspondence matches it (walls and ribs). Nothing when none is stored.
void loadFaceSample(storage::Store& store, storage::Id scan_id, const char* side,
                    engine::FaceAnalysis& face);

}  // namespace towerscan::service
