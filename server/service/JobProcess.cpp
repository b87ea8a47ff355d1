#include "server/service/JobProcess.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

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

pid_t spawn(const std::vector<std::string>& argv, int events_fd) {
  SpawnSetup setup;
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

ChildExit runChild(const std::vector<std::string>& argv,
                   const std::function<void(std::string_view line)>& on_line,
                   const std::function<bool()>& stop_requested) {
  if (argv.empty()) throw std::runtime_error("no analysis process to start");
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error("cannot create the analysis process's pipe: " + errnoText(errno));
  }
  pid_t pid = -1;
  try {
    pid = spawn(argv, fds[1]);
  } catch (...) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw;
  }
  ::close(fds[1]);

  bool stop_sent = false;
  const auto checkStop = [&] {
    if (!stop_sent && stop_requested()) {
      ::kill(pid, SIGTERM);
      stop_sent = true;
    }
  };
  std::string pending;
  char chunk[4096];
  for (;;) {
    checkStop();
    pollfd ready{fds[0], POLLIN, 0};
    const int n_ready = ::poll(&ready, 1, 100);
    if (n_ready < 0 && errno != EINTR) break;
    if (n_ready <= 0) continue;
    const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) break;
    pending.append(chunk, static_cast<std::size_t>(n));
    for (std::size_t end = pending.find('\n'); end != std::string::npos; end = pending.find('\n')) {
      on_line(std::string_view(pending).substr(0, end));
      pending.erase(0, end + 1);
    }
  }
  if (!pending.empty()) on_line(pending);
  ::close(fds[0]);

  // The pipe closes when the child exits; a stop request still reaches a child that closed
  // it early.
  for (;;) {
    int status = 0;
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) return exitOf(status);
    if (done < 0 && errno != EINTR) {
      throw std::runtime_error("cannot wait for the analysis process: " + errnoText(errno));
    }
    checkStop();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string describe(const ChildExit& exit) {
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
