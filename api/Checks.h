#pragma once
/// The documents of assembly checks (service/Checks.h runs them) and the API's links.

#include "service/Checks.h"
#include "storage/Store.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

/// The check's document: the report of `towerscan check --json` plus id, state, scan ids,
/// segments, created_at and links; while not ready, its state and what it waits for.
[[nodiscard]] nlohmann::json checkJson(storage::Store& store, const storage::CheckRow& check);

/// The check's state, scans, segments, tolerance, kind, current, max error and verdict (when
/// it has a report) and links: one row of a listing.
[[nodiscard]] nlohmann::json checkSummary(storage::Store& store, const storage::CheckRow& check);

/// Links of a scan, a job, a check.
[[nodiscard]] std::string scanLink(storage::Id id);
[[nodiscard]] std::string jobLink(storage::Id id);
[[nodiscard]] std::string checkLink(storage::Id id);
/// The listing of the checks that use a scan.
[[nodiscard]] std::string scanChecksLink(storage::Id scan_id);

/// A scan's tower, segment and order, as reports name them.
[[nodiscard]] nlohmann::json segmentRef(const storage::ScanRow& scan);
/// {"upper": segmentRef, "lower": segmentRef} of the check's two scans (a deleted one left out).
[[nodiscard]] nlohmann::json checkSegments(storage::Store& store, const storage::CheckRow& check);

}  // namespace towerscan::api
