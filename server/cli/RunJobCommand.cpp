// `towerscan run-job`: internal, not in the help. The child process in which a worker of
// `towerscan serve` runs its analysis jobs (see server/service/JobProcess.h): it opens the
// server's database itself (SQLite WAL serves both processes), reads job ids from stdin,
// runs each job to its end state and reports log lines and stage timings on its events
// descriptor. It exits at the end of stdin, or after the job a SIGTERM stopped.

#include "server/cli/Commands.h"
#include "server/service/JobProcess.h"
#include "server/service/WorkerPool.h"
#include "storage/ScanFiles.h"
#include "storage/Store.h"

#include <malloc.h>
#include <sys/prctl.h>
#include <unistd.h>
#include <cerrno>
#include <csignal>
#include <iostream>
#include <memory>

namespace towerscan::server {
namespace {

struct RunJobFlags {
  std::string data_dir;
  int threads = 1;
  int progress_interval_ms = 250;
  std::int64_t parent_pid = 0;
};

// Set by SIGTERM (the server's shutdown): the job stops at its next stage boundary. Without
// SA_RESTART, it also ends a wait for the next job id.
volatile std::sig_atomic_t stop_requested = 0;

extern "C" void onStop(int /*signal*/) {
  stop_requested = 1;
}

// Whole lines to the events descriptor. Errors are ignored: without a reader the parent is
// gone, and its death signal ends this process.
void emit(const std::string& line) {
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(kJobEventsFd, line.data() + written, line.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    written += static_cast<std::size_t>(n);
  }
}

int runJobCommand(const RunJobFlags& flags) {
  if (!tieToParent(static_cast<pid_t>(flags.parent_pid))) return kExitFailure;
  // Spawned as /proc/self/exe, it would show as "exe" in ps and top.
  ::prctl(PR_SET_NAME, "towerscan-job");
  struct sigaction on_stop {};
  on_stop.sa_handler = onStop;
  sigemptyset(&on_stop.sa_mask);
  ::sigaction(SIGTERM, &on_stop, nullptr);
  try {
    storage::Store store(storage::DataDir(flags.data_dir).databasePath());
    WorkerOptions options;
    options.analysis.threads = flags.threads;
    options.progress_interval_ms = flags.progress_interval_ms;
    options.log = [](const std::string& line) { emit(logEvent(line)); };
    options.stage_finished = [](std::string_view stage, double ms) { emit(stageEvent(stage, ms)); };
    for (std::string line; stop_requested == 0 && std::getline(std::cin, line);) {
      const storage::Id id = std::stoll(line);
      emit(startEvent(id));
      const auto job = store.job(id);
      if (job && job->state == storage::JobState::Running) {
        runJob(store, *job, options, [] { return stop_requested == 0; });
      } else {
        emit(logEvent("job " + line + " is not running any more; nothing to do"));
      }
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
  command->add_option("--progress-interval-ms", flags->progress_interval_ms,
                      "shortest interval between two progress writes");
  command->add_option("--parent-pid", flags->parent_pid, "the server's pid")->required();
  command->callback([flags, &exit_code] { exit_code = runJobCommand(*flags); });
}

}  // namespace towerscan::server
