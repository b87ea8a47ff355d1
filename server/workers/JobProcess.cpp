#include "server/workers/JobProcess.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <stdexcept>

extern char** environ;

namespace towerscan::server {
namespace {

std::string errnoText(int error) {
  return std::strerror(error);
}

// posix_spawn's attribute and file-action objects, released on every path.
class SpawnSetup {
 public:
  SpawnSetup() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attr);
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
  }
  SpawnSetup(const SpawnSetup&) = delete;
  SpawnSetup& operator=(const SpawnSetup&) = delete;

  posix_spawn_file_actions_t actions{};
  posix_spawnattr_t attr{};
};

pid_t spawn(const std::vector<std::string>& argv, int jobs_fd, int events_fd) {
  SpawnSetup setup;
  posix_spawn_file_actions_adddup2(&setup.actions, jobs_fd, STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&setup.actions, events_fd, kJobEventsFd);
  // The server's sockets and database descriptors stay with the server: a client connection
  // the server closes must not be held open by a child.
  posix_spawn_file_actions_addclosefrom_np(&setup.actions, kJobEventsFd + 1);
  // The server blocks SIGTERM and SIGINT in all threads (one thread sigwaits for them).
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&setup.attr, &none);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGINT);
  posix_spawnattr_setsigdefault(&setup.attr, &defaults);
  // A session of its own: where the kernel groups CPU time by session (autogroup), the
  // analysis then no longer uses up the server's share, and status polls do not wait behind
  // other sessions for it (docs/PERFORMANCE.md "Service").
  posix_spawnattr_setflags(&setup.attr,
                           POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSID);

  std::vector<char*> args;
  for (const auto& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc =
      posix_spawn(&pid, argv.front().c_str(), &setup.actions, &setup.attr, args.data(), environ);
  if (rc != 0) {
    throw std::runtime_error("cannot start the analysis process " + argv.front() + ": " +
                             errnoText(rc));
  }
  return pid;
}

ChildExit exitOf(int status) {
  ChildExit exit;
  if (WIFSIGNALED(status)) {
    exit.signalled = true;
    exit.signal = WTERMSIG(status);
  } else {
    exit.code = WEXITSTATUS(status);
  }
  return exit;
}

}  // namespace

JobRunner::JobRunner(std::vector<std::string> argv) : argv_(std::move(argv)) {
  if (argv_.empty()) throw std::runtime_error("no analysis process to start");
}

JobRunner::~JobRunner() {
  if (pid_ >= 0) reap();
}

void JobRunner::start() {
  // A socket for the job ids, so that writing to a process that has died fails with EPIPE
  // (MSG_NOSIGNAL) instead of raising SIGPIPE.
  int jobs[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, jobs) != 0) {
    throw std::runtime_error("cannot create the analysis process's socket: " + errnoText(errno));
  }
  int events[2];
  if (::pipe2(events, O_CLOEXEC) != 0) {
    const int error = errno;
    ::close(jobs[0]);
    ::close(jobs[1]);
    throw std::runtime_error("cannot create the analysis process's pipe: " + errnoText(error));
  }
  try {
    pid_ = spawn(argv_, jobs[1], events[1]);
  } catch (...) {
    for (const int fd : {jobs[0], jobs[1], events[0], events[1]}) ::close(fd);
    throw;
  }
  ::close(jobs[1]);
  ::close(events[1]);
  to_child_ = jobs[0];
  from_child_ = events[0];
}

ChildExit JobRunner::reap() {
  // Without its stdin the process exits after the job it is running, if any.
  ::close(to_child_);
  ::close(from_child_);
  to_child_ = from_child_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  return exitOf(status);
}

std::optional<ChildExit> JobRunner::run(std::int64_t job_id,
                                        const std::function<void(std::string_view line)>& on_line,
                                        const std::function<bool()>& stop_requested,
                                        const RunLimits& limits, std::string_view lease) {
  using Clock = std::chrono::steady_clock;
  const std::string start_line = startEvent(job_id);
  const std::string done_line = doneEvent(job_id);
  const std::string beat_line = heartbeatEvent();
  bool stop_sent = false;
  for (int attempt = 0;; ++attempt) {
    if (pid_ < 0) start();
    // Appended: GCC 12 flags " " + string (a false -Wrestrict).
    std::string id = std::to_string(job_id);
    if (!lease.empty()) id.append(1, ' ').append(lease);
    id += '\n';
    bool started = false;
    bool unresponsive = false;
    bool cancelled = false;
    auto last_heard = Clock::now();
    auto next_cancel_check = last_heard + std::chrono::seconds(1);
    if (::send(to_child_, id.data(), id.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(id.size())) {
      std::string pending;
      char chunk[4096];
      for (;;) {
        if (!stop_sent && stop_requested()) {
          ::kill(pid_, SIGTERM);
          stop_sent = true;
        }
        const auto now = Clock::now();
        if (limits.cancel_requested && now >= next_cancel_check) {
          next_cancel_check = now + std::chrono::seconds(1);
          if (limits.cancel_requested()) {
            ::kill(pid_, SIGKILL);
            cancelled = true;
            break;
          }
        }
        if (limits.heartbeat_timeout.count() > 0 && now - last_heard > limits.heartbeat_timeout) {
          ::kill(pid_, SIGKILL);
          unresponsive = true;
          break;
        }
        pollfd ready{from_child_, POLLIN, 0};
        const int n_ready = ::poll(&ready, 1, 100);
        if (n_ready < 0 && errno != EINTR) break;
        if (n_ready <= 0) continue;
        const ssize_t n = ::read(from_child_, chunk, sizeof chunk);
        if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
        if (n <= 0) break;
        last_heard = Clock::now();
        pending.append(chunk, static_cast<std::size_t>(n));
        for (std::size_t end = pending.find('\n'); end != std::string::npos;
             end = pending.find('\n')) {
          const std::string line = pending.substr(0, end + 1);
          pending.erase(0, end + 1);
          if (line == done_line) return std::nullopt;
          if (line == start_line) {
            started = true;
          } else if (line != beat_line) {
            on_line(std::string_view(line).substr(0, line.size() - 1));
          }
        }
      }
      if (!pending.empty()) on_line(pending);
    }
    ChildExit exit = reap();
    exit.cancelled = cancelled;
    exit.unresponsive = unresponsive;
    if (unresponsive) exit.silent_s = static_cast<int>(limits.heartbeat_timeout.count());
    // A process that had died while idle never saw this job: start another, once.
    if (started || attempt > 0 || stop_sent || cancelled || unresponsive) return exit;
  }
}

std::string describe(const ChildExit& exit) {
  if (exit.unresponsive) {
    return "sent no heartbeat for " + std::to_string(exit.silent_s) +
           " s (stopped or wedged) and was killed";
  }
  if (exit.cancelled) return "was killed on the job's cancel request";
  if (!exit.signalled) return "exited with status " + std::to_string(exit.code);
  const char* name = sigabbrev_np(exit.signal);
  std::string note = name != nullptr ? std::string("SIG") + name : std::string();
  // What the OOM killer sends; the kernel log says for sure.
  if (exit.signal == SIGKILL) note += ": out of memory?";
  return "killed by signal " + std::to_string(exit.signal) +
         (note.empty() ? "" : " (" + note + ")");
}

bool tieToParent(pid_t parent) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  // The parent may have died before the prctl, when nothing would be sent any more.
  return ::getppid() == parent;
}

std::string startEvent(std::int64_t job_id) {
  return "start " + std::to_string(job_id) + "\n";
}

std::string doneEvent(std::int64_t job_id) {
  return "done " + std::to_string(job_id) + "\n";
}

std::string heartbeatEvent() {
  return "beat\n";
}

std::string logEvent(std::string_view text) {
  std::string line = "log ";
  for (const char c : text) line += (c == '\n' || c == '\r') ? ' ' : c;
  return line + "\n";
}

std::string stageEvent(std::string_view stage, double ms) {
  char number[32];
  std::snprintf(number, sizeof number, "%.3f", ms);
  return "stage " + std::string(stage) + " " + number + "\n";
}

void dispatchEvent(std::string_view line, const std::function<void(const std::string&)>& log,
                   const std::function<void(std::string_view stage, double ms)>& stage) {
  if (line.starts_with("log ")) {
    log(std::string(line.substr(4)));
    return;
  }
  if (line.starts_with("stage ")) {
    const std::string_view rest = line.substr(6);
    const std::size_t space = rest.rfind(' ');
    double ms = 0.0;
    if (space != std::string_view::npos && space > 0) {
      const auto [end, ec] =
          std::from_chars(rest.data() + space + 1, rest.data() + rest.size(), ms);
      if (ec == std::errc() && end == rest.data() + rest.size()) {
        stage(rest.substr(0, space), ms);
        return;
      }
    }
  }
  log("analysis process: " + std::string(line));
}

}  // namespace towerscan::server
