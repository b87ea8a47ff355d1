#include "server/service/WorkerPool.h"

#include "api/Checks.h"
#include "api/ReportJson.h"
#include "api/Stations.h"
#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "engine/io/UnitsCheck.h"
#include "engine/registration/Stations.h"

#include <sys/resource.h>
#include <unistd.h>
#include <chrono>
#include <new>
#include <span>

namespace towerscan::server {
namespace {

using Clock = std::chrono::steady_clock;

// Reader messages name the stored file; a job's reason names the scan instead.
std::string scrub(std::string message, const std::string& path, const std::string& replacement) {
  for (std::size_t at = message.find(path); at != std::string::npos; at = message.find(path, at)) {
    message.replace(at, path.size(), replacement);
    at += replacement.size();
  }
  return message;
}

// A face's picture sample as x, y floats; empty without the face.
std::span<const float> sampleXy(const std::optional<engine::FaceAnalysis>& face) {
  static_assert(sizeof(Eigen::Vector2f) == 2 * sizeof(float));
  if (!face || face->sample_mm.empty()) return {};
  return {face->sample_mm.front().data(), 2 * face->sample_mm.size()};
}

// A row's stored path as a file: relative to the data dir (see DataDir::resolve); a
// worker without a data dir (tests) takes it as it is.
std::filesystem::path scanFile(const WorkerOptions& options, const std::string& stored) {
  if (options.data_dir.empty()) return stored;
  return storage::DataDir(options.data_dir).resolve(stored);
}

std::vector<engine::StationFile> stationFiles(const std::vector<storage::StationFileRow>& rows,
                                              const WorkerOptions& options) {
  std::vector<engine::StationFile> files;
  for (const auto& row : rows) {
    engine::StationFile file;
    file.path = scanFile(options, row.path);
    file.label = row.original_name.value_or("station " + std::to_string(row.index));
    file.format = engine::formatFromExtension("scan." + row.format);
    if (row.transform_json) {
      file.transform = api::transformFromJson(nlohmann::json::parse(*row.transform_json),
                                              "station " + std::to_string(row.index));
    }
    files.push_back(std::move(file));
  }
  return files;
}

struct Stop {
  bool cancelled;  ///< by the user (else by shutdown)
};

}  // namespace

void runJob(storage::Store& store, const storage::JobRow& job, const WorkerOptions& options,
            const std::function<bool()>& keep_going) {
  const auto scan = store.scan(job.scan_id);
  if (!scan) {
    store.failJob(job.id, "scan " + std::to_string(job.scan_id) + " no longer exists");
    return;
  }
  const std::string label = "scan " + std::to_string(scan->id);
  auto last_write = Clock::now() - std::chrono::hours(1);
  std::string last_stage;
  std::optional<Stop> stop;
  const auto boundary = [&](std::string_view stage, double progress) {
    if (!keep_going()) {
      stop = Stop{false};
      return false;
    }
    if (store.cancelRequested(job.id)) {
      stop = Stop{true};
      return false;
    }
    const auto now = Clock::now();
    if (stage != last_stage ||
        now - last_write >= std::chrono::milliseconds(options.progress_interval_ms)) {
      store.updateProgress(job.id, std::string(stage), progress);
      last_stage = stage;
      last_write = now;
    }
    return true;
  };

  std::vector<storage::StationFileRow> station_rows;
  try {
    station_rows = store.stationFiles(scan->id);
    if (!boundary("read", 0.0))
      throw engine::Error("read", "stopped", engine::ErrorKind::Cancelled);
    engine::ReadParams read;
    read.units = engine::parseUnits(scan->units).value_or(engine::Units::Millimetres);
    read.format = engine::formatFromExtension("scan." + scan->format);
    read.progress = [&](std::string_view stage, double share) {
      return boundary(stage, 0.05 * share);
    };
    std::optional<engine::StationsScan> stations;
    engine::ScanData data;
    if (station_rows.empty()) {
      data = engine::readScan(scanFile(options, scan->file_path), read);
    } else {
      engine::StationsParams params;
      params.units = read.units;
      params.register_icp = scan->register_method == "icp";
      params.icp.threads = options.execution.threads;
      stations = engine::readStations(stationFiles(station_rows, options), params);
      data = std::move(stations->data);
    }
    if (options.stage_finished) options.stage_finished("read", data.elapsed_ms);
    // Before the analysis, whose failure on a scan 1000 times too small would say nothing.
    const auto doubt = engine::doubtUnits(engine::boundsOf(data.cloud).extent_mm(), data.units);
    if (doubt) {
      throw engine::Error("units", doubt->likely
                                       ? doubt->message + "; if so, upload it again with units=" +
                                             engine::unitsName(*doubt->likely)
                                       : doubt->message);
    }
    if (!boundary("analyse", 0.05)) {
      throw engine::Error("read", "stopped", engine::ErrorKind::Cancelled);
    }
    const engine::ScanAnalysis analysis =
        engine::analyzeScan(std::move(data.cloud), options.analysis, options.execution, boundary);
    nlohmann::json doc = api::analysisJson(analysis, options.analysis, options.execution);
    doc["read"] = {{"format", engine::formatName(data.format)},
                   {"header_points", data.header_points},
                   {"dropped_nonfinite", data.dropped_nonfinite},
                   {"stations", data.stations},
                   {"elapsed_ms", data.elapsed_ms},
                   {"warnings", data.warnings}};
    if (stations) doc["stations"] = api::stationsJson(*stations);
    // Before the job shows succeeded, so that its stage timings are counted by then.
    if (options.stage_finished) {
      for (const auto& t : analysis.timings) options.stage_finished(t.stage, t.elapsed_ms);
    }
    // Before the analysis, so that an analysed scan always has its pictures' points.
    store.putFaceSamples(scan->id, sampleXy(analysis.upper), sampleXy(analysis.lower));
    store.completeJob(job.id, scan->id,
                      doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                      analysis.upper.has_value(), analysis.lower.has_value());
    if (options.log) options.log("job " + std::to_string(job.id) + " succeeded (" + label + ")");
  } catch (const engine::Error& e) {
    if (e.kind() == engine::ErrorKind::Cancelled) {
      if (stop && !stop->cancelled) {
        store.requeueJob(job.id);
        if (options.log) options.log("job " + std::to_string(job.id) + " re-queued at shutdown");
      } else {
        store.markCancelled(job.id);
        if (options.log) options.log("job " + std::to_string(job.id) + " cancelled");
      }
      return;
    }
    std::string reason = scrub(e.what(), scanFile(options, scan->file_path).string(), label);
    for (const auto& row : station_rows) {
      reason = scrub(reason, scanFile(options, row.path).string(),
                     label + " station " + std::to_string(row.index));
    }
    store.failJob(job.id, reason);
    if (options.log) options.log("job " + std::to_string(job.id) + " failed: " + reason);
  } catch (const std::bad_alloc&) {
    store.failJob(job.id, "out of memory while analysing " + label);
  } catch (const std::exception& e) {
    store.failJob(job.id, "internal error while analysing " + label + "; see the server log");
    if (options.log) options.log("job " + std::to_string(job.id) + " internal error: " + e.what());
  }
}

std::vector<std::string> runJobArguments(const WorkerOptions& options) {
  // Every setting the child's runJob reads from WorkerOptions, explicitly.
  return {options.executable,
          "run-job",
          "--data-dir",
          options.data_dir,
          "--threads",
          std::to_string(options.execution.threads),
          "--progress-interval-ms",
          std::to_string(options.progress_interval_ms),
          "--parent-pid",
          std::to_string(::getpid())};
}

WorkerPool::WorkerPool(storage::Store& store, WorkerOptions options)
    : store_(store), options_(std::move(options)) {}

WorkerPool::~WorkerPool() {
  stop();
}

void WorkerPool::start() {
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this] { loop(); });
}

void WorkerPool::wake() {
  {
    std::lock_guard lock(mutex_);
    ++wakeups_;
  }
  wake_.notify_all();
}

void WorkerPool::stop() {
  stopping_ = true;
  wake_.notify_all();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

void WorkerPool::log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

void WorkerPool::loop() {
  // Analyses are batch work: below the HTTP threads, so status polls stay fast while a job
  // runs. Linux keeps nice per thread; the engine's OpenMP threads and a job's child
  // process inherit it.
  if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10) != 0) {
    log("cannot lower the worker's priority; polls may slow down while jobs run");
  }
  // Started from this thread, which it must not outlive (its death signal follows the thread).
  std::unique_ptr<JobRunner> runner;
  if (!options_.executable.empty()) runner = std::make_unique<JobRunner>(runJobArguments(options_));
  while (!stopping_) {
    std::uint64_t seen = 0;
    {
      std::lock_guard lock(mutex_);
      seen = wakeups_;
    }
    std::optional<storage::JobRow> job;
    try {
      job = store_.claimNextJob();
    } catch (const std::exception& e) {
      log(std::string("cannot take a job: ") + e.what());
    }
    if (!job) {
      std::unique_lock lock(mutex_);
      // The timeout also picks up jobs queued by another process on the same database.
      wake_.wait_for(lock, std::chrono::seconds(2), [&] { return stopping_ || wakeups_ != seen; });
      continue;
    }
    try {
      run(*job, runner.get());
    } catch (const std::exception& e) {
      log("job " + std::to_string(job->id) + ": " + e.what());
    }
  }
}

void WorkerPool::run(const storage::JobRow& job, JobRunner* runner) {
  log("job " + std::to_string(job.id) + " started (scan " + std::to_string(job.scan_id) +
      ", attempt " + std::to_string(job.attempts) + ")");
  if (runner == nullptr) {
    runJob(store_, job, options_, [this] { return !stopping_.load(); });
  } else {
    runInChild(job, *runner);
  }
  // The assembly checks stay here: they are small, and checks_mutex_ keeps two workers
  // that finish neighbours together from creating the same check twice.
  const auto done = store_.job(job.id);
  if (!done) return;
  if (done->state == storage::JobState::Succeeded) {
    afterAnalysis(job.scan_id);
  } else if (done->state == storage::JobState::Failed ||
             done->state == storage::JobState::Cancelled) {
    // runCheck fails a check whose scan's last job failed or was cancelled, with the reason.
    for (const auto& check : store_.unfinishedChecks(job.scan_id)) {
      (void)api::runCheck(store_, check, options_.analysis, options_.execution);
    }
  }
}

void WorkerPool::runInChild(const storage::JobRow& job, JobRunner& runner) {
  const std::string name = "job " + std::to_string(job.id);
  RunLimits limits;
  limits.heartbeat_timeout = std::chrono::seconds(options_.heartbeat_timeout_s);
  limits.cancel_requested = [this, id = job.id] {
    try {
      return store_.cancelRequested(id);
    } catch (const std::exception&) {
      return false;  // asked again in a second
    }
  };
  std::optional<ChildExit> exit;
  try {
    exit = runner.run(
        job.id,
        [this](std::string_view line) {
          dispatchEvent(
              line, [this](const std::string& text) { log(text); },
              [this](std::string_view stage, double ms) {
                if (options_.stage_finished) options_.stage_finished(stage, ms);
              });
        },
        [this] { return stopping_.load(); }, limits);
  } catch (const std::exception& e) {
    settle(name, [&] {
      store_.failJob(job.id,
                     "internal error: the analysis could not be started; see the server log");
    });
    log(name + ": " + e.what());
    return;
  }
  std::optional<storage::JobRow> after;
  settle(name, [&] { after = store_.job(job.id); });
  if (!after || after->state != storage::JobState::Running) return;
  // The job is not at an end state: the process stopped before it installed its handler,
  // crashed, was killed (the OOM killer sends SIGKILL; the watchdog and a cancel too), said
  // done without finishing, or could not write the end state (a full disk).
  if (exit && exit->cancelled) {
    settle(name, [&] { store_.markCancelled(job.id); });
    log(name + " cancelled (analysis process killed)");
    return;
  }
  if (stopping_) {
    settle(name, [&] { store_.requeueJob(job.id); });
    log(name + " re-queued at shutdown");
    return;
  }
  const std::string reason =
      exit ? "analysis process " + describe(*exit) + " before finishing the job"
           : std::string("internal error: the analysis process left the job unfinished");
  settle(name, [&] { store_.failJob(job.id, reason); });
  log(name + " failed: " + reason);
}

void WorkerPool::settle(const std::string& what, const std::function<void()>& write) {
  for (int attempt = 0;; ++attempt) {
    try {
      write();
      if (attempt > 0)
        log(what + ": the job's state was written after " + std::to_string(attempt) +
            " failed attempt(s)");
      return;
    } catch (const std::exception& e) {
      if (attempt == 0) log(what + ": cannot write the job's state (retrying): " + e.what());
    }
    std::unique_lock lock(mutex_);
    if (wake_.wait_for(lock, std::chrono::seconds(1), [this] { return stopping_.load(); })) return;
  }
}

void WorkerPool::afterAnalysis(storage::Id scan_id) {
  // One worker at a time, so two neighbours finishing together create one check, not two.
  std::lock_guard lock(checks_mutex_);
  for (const auto& [upper, lower] : store_.adjacentPairs(scan_id)) {
    if (!store_.checkExists(upper, lower)) {
      // The tower's tolerance as it is when the check is created (both scans are of it).
      const auto scan = store_.scan(upper);
      const auto tower = scan ? store_.tower(scan->tower) : std::nullopt;
      const double tolerance =
          tower && tower->tolerance_mm ? *tower->tolerance_mm : options_.check_tolerance_mm;
      const storage::Id id = store_.createCheck(upper, lower, tolerance, true);
      log("assembly check " + std::to_string(id) + " created for scans " + std::to_string(upper) +
          " and " + std::to_string(lower));
    }
  }
  for (const auto& check : store_.unfinishedChecks(scan_id)) {
    const auto done = api::runCheck(store_, check, options_.analysis, options_.execution);
    log("assembly check " + std::to_string(done.id) + " " + done.state);
  }
}

}  // namespace towerscan::server
