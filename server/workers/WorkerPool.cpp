#include "server/workers/WorkerPool.h"

#include "engine/assembly/AssemblyCheck.h"
#include "service/Checks.h"
#include "service/Webhooks.h"

#include <sys/resource.h>
#include <unistd.h>
#include <chrono>

namespace towerscan::server {

std::vector<std::string> runJobArguments(const WorkerOptions& options) {
  // Every setting the child's runJob reads from WorkerOptions, explicitly.
  std::vector<std::string> arguments = {options.executable,
                                        "run-job",
                                        "--data-dir",
                                        options.data_dir,
                                        "--threads",
                                        std::to_string(options.execution.threads),
                                        "--seed",
                                        std::to_string(options.execution.seed),
                                        "--progress-interval-ms",
                                        std::to_string(options.progress_interval_ms),
                                        "--parent-pid",
                                        std::to_string(::getpid())};
  for (const std::string& assignment : options.analysis_params) {
    arguments.insert(arguments.end(), {"--param", assignment});
  }
  return arguments;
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
    service::runJob(store_, job, options_, [this] { return !stopping_.load(); });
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
    service::runUnfinishedChecks(store_, job.scan_id, options_.analysis, options_.execution,
                                 nullptr);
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
  const service::CheckLog to_log = [this](const std::string& line) { log(line); };
  service::createAutomaticChecks(store_, scan_id, options_.check_tolerance_mm, to_log);
  service::runUnfinishedChecks(store_, scan_id, options_.analysis, options_.execution, to_log);
  if (const auto scan = store_.scan(scan_id)) {
    if (service::noteTowerVerdict(store_, scan->tower, options_.erection))
      log("tower \"" + scan->tower + "\": erection verdict changed");
  }
}

}  // namespace towerscan::server
