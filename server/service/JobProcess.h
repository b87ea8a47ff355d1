#pragma once
/// An analysis in a child process: the plumbing between a worker thread of `towerscan serve`
/// and its `towerscan run-job` child. The child shares no address space, allocator or locks
/// with the HTTP threads, and a crash or an OOM kill takes down the job, not the server.
///
/// The child reports on one pipe, one event per line: "log TEXT" (a job event for the
/// service log) and "stage NAME MS" (a stage duration for /metrics).

#include <sys/types.h>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::server {

/// The file descriptor the child writes its events to.
inline constexpr int kJobEventsFd = 3;

/// How a child process ended.
struct ChildExit {
  bool signalled = false;
  int code = 0;    ///< the exit status, when not signalled
  int signal = 0;  ///< the signal that ended it, when signalled
};

/// Spawns `argv` (argv[0] is the executable's path) in a session of its own, with its events
/// on kJobEventsFd, every other descriptor above stderr closed, the stop signals unblocked
/// and at their defaults; nice is inherited from the calling thread.
/// Calls `on_line` for each line it writes there, asks `stop_requested` every 100 ms and
/// sends SIGTERM once when it turns true, and returns when the child has exited.
/// Throws std::runtime_error when the child cannot be started.
ChildExit runChild(const std::vector<std::string>& argv,
                   const std::function<void(std::string_view line)>& on_line,
                   const std::function<bool()>& stop_requested);

/// "killed by signal 9 (SIGKILL: out of memory?)", "exited with status 1".
[[nodiscard]] std::string describe(const ChildExit& exit);

/// In the child, first thing: die with the parent (SIGKILL when it goes). False when the
/// parent is already gone, i.e. getppid() is no longer `parent`.
[[nodiscard]] bool tieToParent(pid_t parent);

/// The event lines; text is kept on one line.
[[nodiscard]] std::string logEvent(std::string_view text);
[[nodiscard]] std::string stageEvent(std::string_view stage, double ms);

/// Dispatches one event line; unknown or malformed lines go to `log` as they are, so that
/// nothing the child said is lost.
void dispatchEvent(std::string_view line, const std::function<void(const std::string&)>& log,
                   const std::function<void(std::string_view stage, double ms)>& stage);

}  // namespace towerscan::server
