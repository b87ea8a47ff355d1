#include "server/workers/WorkerPool.h"

#include "engine/assembly/AssemblyCheck.h"
#include "service/AnalysisParamTable.h"
#include "service/Checks.h"
#include "service/Webhooks.h"

#include "storage/JobListener.h"

#include <sys/resource.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <climits>
#include <random>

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

namespace {

using Clock = std::chrono::steady_clock;

// host:pid:random, unique per process (a restarted node must not hold its old leases).
std::string makeNodeId() {
  char host[HOST_NAME_MAX + 1] = {};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::random_device random;
  char part[9];
  std::snprintf(part, sizeof part, "%08x", random());
  return std::string(host[0] != '\0' ? host : "node") + ":" + std::to_string(::getpid()) + ":" +
         part;
}

}  // namespace

WorkerOptions workerOptions(const ServeConfig& config, const std::string& data_dir,
                            std::shared_ptr<const storage::FileStore> files) {
  WorkerOptions options;
  options.workers = config.workers;
  options.execution.threads = config.threads_per_job;
  options.execution.seed = config.seed;
  options.analysis_params = config.analysis_params;
  for (const auto& assignment : config.analysis_params) {
    service::setAnalysisParam(options.analysis, assignment);
  }
  // Each analysis runs in a child process of this binary: it shares no memory or locks
  // with the HTTP threads, and a crash or an OOM kill fails the job, not the server.
  options.executable = "/proc/self/exe";
  options.data_dir = data_dir;
  options.heartbeat_timeout_s = config.job_heartbeat_timeout_s;
  options.check_tolerance_mm = config.check_tolerance_mm;
  options.lease_s = config.job_lease_s;
  options.max_attempts = config.job_attempts;
  options.database_url = config.database_url;
  options.files = std::move(files);
  options.erection.tolerances.verticality_ratio = config.erection_verticality_ratio;
  options.erection.tolerances.verticality_mm = config.erection_verticality_mm;
  options.erection.tolerances.corner_step_mm = config.erection_corner_step_mm;
  options.erection.tolerances.min_contact_ratio = config.erection_min_contact_ratio;
  options.erection.corrections.max_shim_mm = config.erection_max_shim_mm;
  return options;
}

WorkerPool::WorkerPool(storage::Store& store, WorkerOptions options)
    : store_(store), options_(std::move(options)) {
  claim_.node = options_.node_id.empty() ? makeNodeId() : options_.node_id;
  claim_.lease_ms = std::int64_t{options_.lease_s} * 1000;
  claim_.max_attempts = options_.max_attempts;
}

WorkerPool::~WorkerPool() {
  stop();
}

void WorkerPool::start() {
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this] { loop(); });
  if (options_.workers > 0) threads_.emplace_back([this] { createMissedChecks(); });
  if (options_.workers > 0 && !options_.database_url.empty()) {
    threads_.emplace_back([this] { listen(); });
  }
}

void WorkerPool::listen() {
  while (!stopping_) {
    try {
      storage::JobListener listener(options_.database_url);
      // A job queued while the listener was away is found now, not at the fallback poll.
      wake();
      while (!stopping_) {
        if (listener.wait(std::chrono::milliseconds(500))) wake();
      }
    } catch (const std::exception& e) {
      log(std::string("job notifications: ") + e.what() + "; polling until reconnected");
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, std::chrono::seconds(5), [this] { return stopping_.load(); });
    }
  }
}

void WorkerPool::expireLapsed() {
  std::vector<storage::JobRow> ended;
  try {
    ended = store_.expireLapsedJobs(options_.max_attempts);
  } catch (const std::exception& e) {
    log(std::string("cannot end lapsed jobs: ") + e.what());
    return;
  }
  for (const auto& job : ended) {
    log("job " + std::to_string(job.id) + " " + std::string(storage::jobStateName(job.state)) +
        ": " + job.error.value_or(""));
    try {
      service::runUnfinishedChecks(store_, job.scan_id, options_.analysis, options_.execution,
                                   nullptr);
    } catch (const std::exception& e) {
      log("job " + std::to_string(job.id) + ": " + e.what());
    }
  }
}

std::chrono::milliseconds WorkerPool::idleWait() {
  // With NOTIFY the poll is only the fallback for a lost notification.
  std::chrono::milliseconds wait =
      options_.database_url.empty() ? std::chrono::seconds(2) : std::chrono::seconds(30);
  try {
    // Wake when a running job's lease lapses, to take it over at once.
    if (const auto lapse = store_.msUntilNextLapse()) {
      wait =
          std::clamp(std::chrono::milliseconds(*lapse + 50), std::chrono::milliseconds(250), wait);
    }
  } catch (const std::exception&) {
    // The poll as it is.
  }
  return wait;
}

storage::LeaseState WorkerPool::heartbeat(const storage::JobRow& job, Clock::time_point& renewed) {
  const auto now = Clock::now();
  if (now - renewed >= std::chrono::milliseconds(claim_.lease_ms / 3)) {
    const auto state = store_.renewLease(job.id, job.lease_owner.value_or(""), claim_.lease_ms);
    renewed = now;
    return state;
  }
  return store_.cancelRequested(job.id) ? storage::LeaseState::CancelRequested
                                        : storage::LeaseState::Held;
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
    expireLapsed();
    std::optional<storage::JobRow> job;
    try {
      job = store_.claimNextJob(claim_);
    } catch (const std::exception& e) {
      log(std::string("cannot take a job: ") + e.what());
    }
    if (!job) {
      const auto wait = idleWait();
      std::unique_lock lock(mutex_);
      // The timeout also picks up jobs queued by another process on the same database.
      wake_.wait_for(lock, wait, [&] { return stopping_ || wakeups_ != seen; });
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
    // On this thread the lease is renewed at the analysis's stage boundaries.
    auto renewed = Clock::now();
    service::runJob(store_, job, options_, [&] {
      try {
        (void)heartbeat(job, renewed);
      } catch (const std::exception&) {
        // Renewed at the next boundary.
      }
      return !stopping_.load();
    });
  } else {
    runInChild(job, *runner);
  }
  // The assembly checks stay here: they are small, and checks_mutex_ keeps two workers
  // that finish neighbours together from creating the same check twice. A job that passed
  // to another worker is that worker's to follow up.
  const auto done = store_.job(job.id);
  if (!done || done->lease_owner != job.lease_owner) return;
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
  const std::string holder = job.lease_owner.value_or("");
  RunLimits limits;
  limits.heartbeat_timeout = std::chrono::seconds(options_.heartbeat_timeout_s);
  // Asked every second: the lease's renewal when due, else the cancel flag. A cancel asked
  // on any node, or a lease lost to another worker, kills the analysis process.
  auto renewed = Clock::now();
  limits.cancel_requested = [&] {
    try {
      return heartbeat(job, renewed) != storage::LeaseState::Held;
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
        [this] { return stopping_.load(); }, limits, holder);
  } catch (const std::exception& e) {
    settle(name, [&] {
      store_.failJob(
          job.id, "internal error: the analysis could not be started; see the server log", holder);
    });
    log(name + ": " + e.what());
    return;
  }
  std::optional<storage::JobRow> after;
  settle(name, [&] { after = store_.job(job.id); });
  if (!after || after->state != storage::JobState::Running) return;
  if (after->lease_owner != job.lease_owner) {
    log(name + ": its lease lapsed and " + after->lease_owner.value_or("another worker") +
        " took it over; this worker's analysis process was stopped");
    return;
  }
  // The job is not at an end state: the process stopped before it installed its handler,
  // crashed, was killed (the OOM killer sends SIGKILL; the watchdog and a cancel too), said
  // done without finishing, or could not write the end state (a full disk).
  if (exit && exit->cancelled) {
    settle(name, [&] { store_.markCancelled(job.id, holder); });
    log(name + " cancelled (analysis process killed)");
    return;
  }
  if (stopping_) {
    settle(name, [&] { store_.requeueJob(job.id, holder); });
    log(name + " re-queued at shutdown");
    return;
  }
  const std::string reason =
      exit ? "analysis process " + describe(*exit) + " before finishing the job"
           : std::string("internal error: the analysis process left the job unfinished");
  settle(name, [&] { store_.failJob(job.id, reason, holder); });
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

void WorkerPool::createMissedChecks() {
  storage::ScanFilter analysed;
  analysed.state = storage::JobState::Succeeded;
  analysed.current = true;
  const service::CheckLog to_log = [this](const std::string& line) { log(line); };
  try {
    for (storage::Id after = 0; !stopping_;) {
      const std::vector<storage::ScanRow> page = store_.scansPage(analysed, after, 200);
      if (page.empty()) return;
      for (const storage::ScanRow& scan : page) {
        if (stopping_) return;
        std::lock_guard lock(checks_mutex_);
        service::createAutomaticChecks(store_, scan.id, options_.check_tolerance_mm, to_log);
        service::runUnfinishedChecks(store_, scan.id, options_.analysis, options_.execution,
                                     to_log);
      }
      after = page.back().id;
    }
  } catch (const std::exception& e) {
    // The next start tries again; the jobs are not held up by it.
    log(std::string("the start's sweep for missed automatic checks stopped: ") + e.what());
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
