#pragma once
/// The worker pool: N threads take jobs from the persistent queue (SQLite or PostgreSQL) and
/// run read → analyse → store → assembly checks (service/). Each job is held by a lease the
/// worker renews while it runs, so that pools on many nodes can share one queue. The only threads
/// of the service besides HTTP's. With `WorkerOptions::executable` each thread runs its jobs' read
/// → analyse → store (service::runJob) in a child process of its own (`towerscan run-job`, see
/// JobProcess.h) and waits for each.

#include "server/workers/Config.h"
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
  /// This process's id in the leases of its jobs; empty: host name, pid and a random part.
  std::string node_id;
  /// A claimed job's lease, renewed every third of it while the job runs; a job whose lease
  /// lapsed (its node died) is taken over by another worker, seconds.
  int lease_s = 30;
  /// Attempts a job whose lease lapsed may have; then it fails with the reason.
  int max_attempts = 3;
  /// A PostgreSQL URL: idle workers wait for NOTIFY on a connection of their own, with a
  /// 30 s fallback poll. Empty (SQLite): they poll every 2 s.
  std::string database_url;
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
  void listen();
  /// Ends the lapsed jobs out of attempts and fails their scans' pending checks.
  void expireLapsed();
  /// How long an idle worker waits for a wake-up: its poll, or until a lease lapses.
  [[nodiscard]] std::chrono::milliseconds idleWait();
  void run(const storage::JobRow& job, JobRunner* runner);
  void runInChild(const storage::JobRow& job, JobRunner& runner);
  /// Renews the job's lease when a third of it has passed since `renewed`; otherwise asks
  /// only for the cancel flag.
  storage::LeaseState heartbeat(const storage::JobRow& job,
                                std::chrono::steady_clock::time_point& renewed);
  void afterAnalysis(storage::Id scan_id);
  /// Makes the automatic checks a node killed between a job's success and its checks left
  /// unmade: every current analysed scan's pairs get theirs (createAutomaticChecks makes only
  /// the missing ones). Run once at start, beside the workers.
  void createMissedChecks();
  /// Runs `write` until it succeeds (a full disk may refuse it for a while), so that a job
  /// never stays running with no process behind it; gives up only at shutdown, after which
  /// the next start re-queues the job.
  void settle(const std::string& what, const std::function<void()>& write);
  void log(const std::string& line) const;

  storage::Store& store_;
  WorkerOptions options_;
  storage::JobClaim claim_;
  std::atomic<bool> stopping_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::uint64_t wakeups_ = 0;
  std::mutex checks_mutex_;
  std::vector<std::thread> threads_;
};

/// The pool's options from the settings of `serve` or `worker`: each job in a child process
/// of this binary, with the data dir `data_dir` (absolute) and the node's `files`. The log and
/// stage sinks are the caller's.
[[nodiscard]] WorkerOptions workerOptions(const ServeConfig& config, const std::string& data_dir,
                                          std::shared_ptr<const storage::FileStore> files);

/// The arguments of the child process that runs jobs with `options`: `executable run-job
/// --data-dir … --threads … --progress-interval-ms … --parent-pid …`.
[[nodiscard]] std::vector<std::string> runJobArguments(const WorkerOptions& options);

}  // namespace towerscan::server
