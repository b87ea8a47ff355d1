#pragma once
/// An analysis in a child process: the plumbing between a worker thread of `towerscan serve`
/// and its `towerscan run-job` child. The child shares no address space, allocator or locks
/// with the HTTP threads, and a crash or an OOM kill takes down the job, not the server.
///
/// The child reports on one pipe, one event per line: "start ID" and "done ID" around each
/// job, "log TEXT" (a job event for the service log), "stage NAME MS" (a stage duration
/// for /metrics) and, every kHeartbeatInterval while a job runs, "beat" (it is alive).

#include <sys/types.h>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::server {

/// The file descriptor the child writes its events to.
inline constexpr int kJobEventsFd = 3;

/// How often a child sends "beat" while it runs a job.
inline constexpr std::chrono::seconds kHeartbeatInterval{1};

/// How a child process ended.
struct ChildExit {
  bool signalled = false;
  int code = 0;    ///< the exit status, when not signalled
  int signal = 0;  ///< the signal that ended it, when signalled
  /// Killed by the runner: it said nothing for `silent_s` seconds (stopped, wedged).
  bool unresponsive = false;
  int silent_s = 0;
  /// Killed by the runner because the job's cancel was requested.
  bool cancelled = false;
};

/// What JobRunner::run watches besides the job's events.
struct RunLimits {
  /// Asked about once a second; true kills the process (SIGKILL): a cancel takes effect
  /// at once, not at a stage boundary that may be minutes away. Empty: never.
  std::function<bool()> cancel_requested;
  /// No line at all (heartbeats included) for this long kills the process; 0: no limit.
  std::chrono::seconds heartbeat_timeout{0};
};

/// The analysis process of one worker: started on its first job, it runs jobs one at a time
/// (their ids, each with its lease, on its stdin, one per line) and reports "start ID", the job's
/// events and "done ID" on kJobEventsFd. One process for many jobs, since starting the binary (its
/// 90 shared libraries) costs 40 ms on an idle machine and seconds while uploads fill the page
/// cache. If it dies, the next job starts a new one. Not thread-safe: one per worker thread,
/// which must outlive it (the process's death signal follows the spawning thread).
class JobRunner {
 public:
  /// `argv[0]` is the executable's path.
  explicit JobRunner(std::vector<std::string> argv);
  /// Closes the process's stdin and waits for it to exit.
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  /// Runs job `job_id`: starts the process if needed (in a session of its own, with every
  /// descriptor above stderr but kJobEventsFd closed, the stop signals unblocked and at
  /// their defaults, nice inherited from the calling thread), sends the id and hands each
  /// event line but heartbeats to `on_line` until the job is done. Asks `stop_requested`
  /// every 100 ms and sends SIGTERM once when it turns true (the job stops at its next
  /// stage boundary); kills the process as `limits` say. Returns nullopt when the job is
  /// done, or how the process ended before that.
  /// Throws std::runtime_error when the process cannot be started.
  /// `lease`, when given, follows the id on its line ("ID LEASE"): the child runs the job
  /// only while it is held under that lease.
  std::optional<ChildExit> run(std::int64_t job_id,
                               const std::function<void(std::string_view line)>& on_line,
                               const std::function<bool()>& stop_requested,
                               const RunLimits& limits = {}, std::string_view lease = {});

  /// The process's pid, -1 when none runs.
  [[nodiscard]] pid_t pid() const { return pid_; }

 private:
  void start();
  ChildExit reap();

  std::vector<std::string> argv_;
  pid_t pid_ = -1;
  int to_child_ = -1;
  int from_child_ = -1;
};

/// "killed by signal 9 (SIGKILL: out of memory?)", "exited with status 1".
[[nodiscard]] std::string describe(const ChildExit& exit);

/// In the child, first thing: die with the parent (SIGKILL when it goes). False when the
/// parent is already gone, i.e. getppid() is no longer `parent`.
[[nodiscard]] bool tieToParent(pid_t parent);

/// The event lines; text is kept on one line.
[[nodiscard]] std::string logEvent(std::string_view text);
[[nodiscard]] std::string stageEvent(std::string_view stage, double ms);
[[nodiscard]] std::string startEvent(std::int64_t job_id);
[[nodiscard]] std::string doneEvent(std::int64_t job_id);
[[nodiscard]] std::string heartbeatEvent();

/// Dispatches one "log" or "stage" line; unknown or malformed lines go to `log` as they are,
/// so that nothing the child said is lost.
void dispatchEvent(std::string_view line, const std::function<void(const std::string&)>& log,
                   const std::function<void(std::string_view stage, double ms)>& stage);

}  // namespace towerscan::server
