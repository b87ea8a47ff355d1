#pragma once
/// The analysis job: read a stored scan (one file or its stations), analyse it, store the
/// analysis and the faces' picture samples, and end the job. No threads, no processes and
/// no HTTP: server/workers/ runs it on its threads or in `towerscan run-job`.

#include "engine/pipeline/Analyze.h"
#include "engine/registration/Stations.h"
#include "storage/FileStore.h"
#include "storage/Store.h"

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::service {

struct JobOptions {
  /// Engine parameters.
  engine::AnalysisParams analysis;
  /// The seed, and each job's thread count.
  engine::Execution execution;
  /// Shortest interval between two progress writes to the database, ms.
  int progress_interval_ms = 250;
  /// Receives one line per job event (finish, failure).
  std::function<void(const std::string&)> log;
  /// Receives stage durations, ms: the read as soon as it is done, the engine's stages
  /// when the analysis has succeeded (its timings come with its result).
  std::function<void(std::string_view stage, double ms)> stage_finished;
  /// Where the scans' files are stored (their rows hold the keys); required.
  std::shared_ptr<const storage::FileStore> files;
  /// The data dir, for a job run in another process (`towerscan run-job --data-dir`).
  std::string data_dir;
};

/// The station files of a stored multi-station scan, as the engine reads them: `opened` are
/// the rows' files, in order, open for as long as the result is read.
[[nodiscard]] std::vector<engine::StationFile> stationFiles(
    const std::vector<storage::StationFileRow>& rows,
    const std::vector<std::unique_ptr<storage::ReadableFile>>& opened);

/// Runs one job to its end state on the calling thread. `keep_going()` false at a stage
/// boundary puts the job back in the queue; a cancel request marks it cancelled.
void runJob(storage::Store& store, const storage::JobRow& job, const JobOptions& options,
            const std::function<bool()>& keep_going);

}  // namespace towerscan::service
