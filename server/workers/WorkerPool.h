#pragma once
/// The worker pool: N threads take jobs from the persistent queue in SQLite and run
/// read → analyse → store → assembly checks (service/). The only threads of the service
/// besides HTTP's. With `WorkerOptions::executable` each thread runs its jobs' read →
/// analyse → store (service::runJob) in a child process of its own (`towerscan run-job`, see
/// JobProcess.h) and waits for each.

#include "server/workers/JobProcess.h"
#include "service/AnalysisJob.h"
#include "service/Erection.h"
#include "storage/Store.h"

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace towerscan::server {

/// The job's options (each job's; `data_dir` is also the one the child opens its database
/// in, with `executable`) and the pool's.
struct WorkerOptions : service::JobOptions {
  /// Jobs run at once.
  int workers = 1;
  /// Tolerance of the automatic checks of a tower without its own, mm.
  double check_tolerance_mm = 10.0;
  /// `analysis` as NAME=VALUE assignments, which the child process is given.
  std::vector<std::string> analysis_params;
  /// When set, the program run as each job's child process (the server's own binary,
  /// /proc/self/exe); empty runs the job on the worker thread.
  std::string executable;
  /// With `executable`: a child silent this long (it beats every second) is killed and
  /// its job failed, seconds.
  int heartbeat_timeout_s = 60;
  /// Erection tolerances of a tower without its own: its verdict is judged after each
  /// analysis, for the tower.verdict_changed webhook.
  service::ErectionDefaults erection;
};

/// Thread-safe: wake() and stop() may be called from any thread.
class WorkerPool {
 public:
  WorkerPool(storage::Store& store, WorkerOptions options);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  void start();
  /// A job was queued.
  void wake();
  /// Running jobs stop at their next stage boundary and go back to the queue; joins.
  void stop();

 private:
  void loop();
  void run(const storage::JobRow& job, JobRunner* runner);
  void runInChild(const storage::JobRow& job, JobRunner& runner);
  void afterAnalysis(storage::Id scan_id);
  /// Runs `write` until it succeeds (a full disk may refuse it for a while), so that a job
  /// never stays running with no process behind it; gives up only at shutdown, after which
  /// the next start re-queues the job.
  void settle(const std::string& what, const std::function<void()>& write);
  void log(const std::string& line) const;

  storage::Store& store_;
  WorkerOptions options_;
  std::atomic<bool> stopping_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::uint64_t wakeups_ = 0;
  std::mutex checks_mutex_;
  std::vector<std::thread> threads_;
};

/// The arguments of the child process that runs jobs with `options`: `executable run-job
/// --data-dir … --threads … --progress-interval-ms … --parent-pid …`.
[[nodiscard]] std::vector<std::string> runJobArguments(const WorkerOptions& options);

}  // namespace towerscan::server
