#pragma once
/// A stored tower's virtual erection (issue 18): the stored analyses of each segment's current
/// scan (its newest), stacked in `order`, seated joint by joint, with the corrections; nothing
/// is analysed again. A segment whose current scan has no analysis breaks the chain there.

#include "engine/assembly/Erection.h"
#include "engine/assembly/ErectionCorrections.h"
#include "storage/Store.h"

#include <string>
#include <vector>

namespace towerscan::service {

/// The server's defaults of the tolerances a tower does not set itself.
struct ErectionDefaults {
  engine::ErectionTolerances tolerances;
  engine::CorrectionParams corrections;
};

/// The tower's tolerances: its own (PUT /api/v1/towers/{tower}) over `defaults`.
[[nodiscard]] ErectionDefaults towerErectionSettings(const storage::TowerRow& tower,
                                                     const ErectionDefaults& defaults);

struct TowerErection {
  std::string tower;
  /// Per segment of `segments`: the scan used (0 when the segment has none) and its sha256.
  std::vector<storage::Id> scans;
  std::vector<std::string> sha256;
  /// The analyses the segments point into (one per segment, empty where there is none).
  std::vector<engine::ScanAnalysis> analyses;
  std::vector<engine::ErectionSegment> segments;
  ErectionDefaults settings;
  engine::ErectionResult erection;
  engine::CorrectionResult corrections;
  /// Segments left out (no order), said once each.
  std::vector<std::string> warnings;

  TowerErection() = default;
  // `segments` points into `analyses`: moving keeps the buffers, copying would not.
  TowerErection(const TowerErection&) = delete;
  TowerErection& operator=(const TowerErection&) = delete;
  TowerErection(TowerErection&&) = default;
  TowerErection& operator=(TowerErection&&) = default;
};

/// Erects `tower` from its stored analyses. Throws engine::Error("erection", …, NotFound) for
/// no such tower, and engine::Error("erection", …) when fewer than two segments have an order.
[[nodiscard]] TowerErection erectStoredTower(storage::Store& store, const std::string& tower,
                                             const ErectionDefaults& defaults);

}  // namespace towerscan::service
