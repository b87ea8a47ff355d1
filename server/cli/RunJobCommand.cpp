// `towerscan run-job`: internal, not in the help. The child process in which a worker of
// `towerscan serve` runs its analysis jobs (see server/workers/JobProcess.h): it opens the
// server's database itself (SQLite WAL serves both processes; PostgreSQL by the
// TOWERSCAN_DATABASE_URL the server set), reads job ids from stdin,
// runs each job to its end state and reports log lines and stage timings on its events
// descriptor. It exits at the end of stdin, or after the job a SIGTERM stopped.

#include "server/cli/Commands.h"
#include "server/workers/JobProcess.h"
#include "service/AnalysisJob.h"
#include "service/AnalysisParamTable.h"
#include "storage/ScanFiles.h"
#include "storage/SharedDirStore.h"
#include "storage/Store.h"

#include <malloc.h>
#include <sys/prctl.h>
#include <unistd.h>
#include <cerrno>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

namespace towerscan::server {
namespace {

struct RunJobFlags {
  std::string data_dir;
  int threads = 1;
  std::uint64_t seed = 1;
  std::vector<std::string> params;
  int progress_interval_ms = 250;
  std::int64_t parent_pid = 0;
};

// Set by SIGTERM (the server's shutdown): the job stops at its next stage boundary. Without
// SA_RESTART, it also ends a wait for the next job id.
volatile std::sig_atomic_t stop_requested = 0;

extern "C" void onStop(int /*signal*/) {
  stop_requested = 1;
}

std::mutex emit_mutex;

// Whole lines to the events descriptor, one writer at a time (the heartbeat thread also
// writes). Errors are ignored: without a reader the parent is gone, and its death signal
// ends this process.
void emit(const std::string& line) {
  const std::lock_guard lock(emit_mutex);
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(kJobEventsFd, line.data() + written, line.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    written += static_cast<std::size_t>(n);
  }
}

// Sends "beat" every kHeartbeatInterval while a job runs, from a thread of its own, so that
// the server's watchdog can tell a long stage from a stopped or wedged process.
class Heartbeat {
 public:
  Heartbeat() {
    // SIGTERM must reach the main thread, where it ends the wait for the next job id: the
    // thread starts with it blocked.
    sigset_t term;
    sigemptyset(&term);
    sigaddset(&term, SIGTERM);
    sigset_t before;
    pthread_sigmask(SIG_BLOCK, &term, &before);
    thread_ = std::thread([this] {
      std::unique_lock lock(mutex_);
      while (!quit_) {
        if (beating_) emit(heartbeatEvent());
        wake_.wait_for(lock, kHeartbeatInterval);
      }
    });
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
  }
  ~Heartbeat() {
    {
      const std::lock_guard lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

  void beating(bool on) {
    const std::lock_guard lock(mutex_);
    beating_ = on;
  }

 private:
  std::mutex mutex_;
  std::condition_variable wake_;
  bool beating_ = false;
  bool quit_ = false;
  std::thread thread_;
};

int runJobCommand(const RunJobFlags& flags) {
  if (!tieToParent(static_cast<pid_t>(flags.parent_pid))) return kExitFailure;
  // Spawned as /proc/self/exe, it would show as "exe" in ps and top.
  ::prctl(PR_SET_NAME, "towerscan-job");
  struct sigaction on_stop {};
  on_stop.sa_handler = onStop;
  sigemptyset(&on_stop.sa_mask);
  ::sigaction(SIGTERM, &on_stop, nullptr);
  try {
    const char* url = std::getenv("TOWERSCAN_DATABASE_URL");
    const std::unique_ptr<storage::Store> opened =
        storage::openStore(url ? url : "", storage::DataDir(flags.data_dir).databasePath());
    storage::Store& store = *opened;
    service::JobOptions options;
    options.files = std::make_shared<const storage::SharedDirStore>(flags.data_dir);
    options.execution.threads = flags.threads;
    options.execution.seed = flags.seed;
    for (const auto& assignment : flags.params)
      service::setAnalysisParam(options.analysis, assignment);
    options.progress_interval_ms = flags.progress_interval_ms;
    options.log = [](const std::string& line) { emit(logEvent(line)); };
    options.stage_finished = [](std::string_view stage, double ms) { emit(stageEvent(stage, ms)); };
    Heartbeat heartbeat;
    for (std::string line; stop_requested == 0 && std::getline(std::cin, line);) {
      // "ID" or "ID LEASE": the job runs only while it is still held under that lease.
      const std::size_t space = line.find(' ');
      const storage::Id id = std::stoll(line.substr(0, space));
      const std::string lease = space == std::string::npos ? "" : line.substr(space + 1);
      emit(startEvent(id));
      heartbeat.beating(true);
      const auto job = store.job(id);
      if (job && job->state == storage::JobState::Running &&
          (lease.empty() || job->lease_owner == lease)) {
        service::runJob(store, *job, options, [] { return stop_requested == 0; });
      } else {
        emit(logEvent("job " + std::to_string(id) +
                      " is not running under this worker's lease any more; nothing to do"));
      }
      heartbeat.beating(false);
      emit(doneEvent(id));
      // An idle analysis process holds no memory of its last scan.
      ::malloc_trim(0);
    }
  } catch (const std::exception& e) {
    emit(logEvent(std::string("analysis process: ") + e.what()));
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void registerRunJobCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand("run-job", "internal: one job of `towerscan serve`");
  command->group("");  // hidden from the help
  auto flags = std::make_shared<RunJobFlags>();
  command->add_option("--data-dir", flags->data_dir, "the server's data dir")->required();
  command->add_option("--threads", flags->threads, "engine threads");
  command->add_option("--seed", flags->seed, "seed of the random stages");
  command->add_option("--param", flags->params, "an analysis parameter, NAME=VALUE (repeatable)");
  command->add_option("--progress-interval-ms", flags->progress_interval_ms,
                      "shortest interval between two progress writes");
  command->add_option("--parent-pid", flags->parent_pid, "the server's pid")->required();
  command->callback([flags, &exit_code] { exit_code = runJobCommand(*flags); });
}

}  // namespace towerscan::server
