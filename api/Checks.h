#pragma once
/// Assembly checks between stored analyses, shared by the HTTP handlers (computed at
/// once when both analyses exist) and the worker pool (when the second one lands).

#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"
#include "storage/Store.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

/// The check's placement settings and tolerance as engine parameters.
[[nodiscard]] engine::AssemblyParams assemblyParams(const storage::CheckRow& check);

/// A stored design x hint, "x,y,z"; nullopt when it is not three finite numbers, not all 0.
[[nodiscard]] std::optional<Eigen::Vector3d> parseDesignX(const std::string& text);

/// Computes check `id` from the two stored analyses when both exist and stores the
/// report (or the reason it failed). Returns the updated row; a check still waiting for
/// an analysis stays pending, unless that scan's last job failed or was cancelled, which
/// fails the check with the job's reason. Thread-safe (the store is).
storage::CheckRow runCheck(storage::Store& store, const storage::CheckRow& check,
                           const engine::AnalysisParams& params,
                           const engine::Execution& execution);

/// The check's document: the report of `towerscan check --json` plus id, state, scan ids,
/// segments, created_at and links; while not ready, its state and what it waits for.
[[nodiscard]] nlohmann::json checkJson(storage::Store& store, const storage::CheckRow& check);

/// Links of a scan, a job, a check.
[[nodiscard]] std::string scanLink(storage::Id id);
[[nodiscard]] std::string jobLink(storage::Id id);
[[nodiscard]] std::string checkLink(storage::Id id);

/// A scan's tower, segment and order, as reports name them.
[[nodiscard]] nlohmann::json segmentRef(const storage::ScanRow& scan);
/// {"upper": segmentRef, "lower": segmentRef} of the check's two scans (a deleted one left out).
[[nodiscard]] nlohmann::json checkSegments(storage::Store& store, const storage::CheckRow& check);

}  // namespace towerscan::api
