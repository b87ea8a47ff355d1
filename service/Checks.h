#pragma once
/// Assembly checks between stored analyses: run by the HTTP handlers (at once when both
/// analyses exist) and by the workers (when the second one lands), manual or automatic.

#include "engine/assembly/AssemblyCheck.h"
#include "engine/pipeline/Analyze.h"
#include "storage/Store.h"

#include <functional>
#include <optional>
#include <string>

namespace towerscan::service {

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

using CheckLog = std::function<void(const std::string&)>;

/// The tolerance of a tower's checks: its own (PUT /api/v1/towers/{tower}), else `default_mm`.
[[nodiscard]] double towerTolerance(storage::Store& store, const std::string& tower,
                                    double default_mm);

/// Creates the automatic check of each neighbour pair of `scan_id` that has none, with the
/// tower's tolerance (towerTolerance); `log` (if set) gets a line per check created. The caller
/// serialises calls, so that two neighbours finishing together create one check, not two.
void createAutomaticChecks(storage::Store& store, storage::Id scan_id, double default_tolerance_mm,
                           const CheckLog& log);

/// Runs every unfinished check of `scan_id` (runCheck); `log` (if set) gets its end state.
void runUnfinishedChecks(storage::Store& store, storage::Id scan_id,
                         const engine::AnalysisParams& params, const engine::Execution& execution,
                         const CheckLog& log);

}  // namespace towerscan::service
