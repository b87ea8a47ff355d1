#include "server/workers/JobProcess.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>
#include <csignal>

namespace towerscan::server {
namespace {

struct Heard {
  std::vector<std::string> logs;
  std::vector<std::pair<std::string, double>> stages;
};

// As runChild hands them over: without their newline.
Heard dispatchAll(const std::vector<std::string>& lines) {
  Heard heard;
  for (std::string line : lines) {
    if (line.ends_with('\n')) line.pop_back();
    EXPECT_EQ(line.find('\n'), std::string::npos);
    dispatchEvent(
        line, [&](const std::string& text) { heard.logs.push_back(text); },
        [&](std::string_view stage, double ms) { heard.stages.emplace_back(stage, ms); });
  }
  return heard;
}

// A shell as the analysis process; `lines` collects what it reports.
struct ShellRunner {
  explicit ShellRunner(const std::string& script) : runner({"/bin/sh", "-c", script}) {}
  std::optional<ChildExit> run(
      std::int64_t job, const std::function<bool()>& stop = [] { return false; }) {
    return runner.run(
        job, [this](std::string_view line) { lines.emplace_back(line); }, stop);
  }
  JobRunner runner;
  std::vector<std::string> lines;
};

const std::string kLoop = "while read id; do echo \"start $id\" >&3; ";
const std::string kDone = "echo \"done $id\" >&3; done";

TEST(JobEvents, LogAndStageLinesRoundTrip) {
  const Heard heard =
      dispatchAll({logEvent("job 3 failed:\nline two"), stageEvent("contours.upper", 12.5)});
  ASSERT_EQ(heard.logs.size(), 1u);
  EXPECT_EQ(heard.logs[0], "job 3 failed: line two");
  ASSERT_EQ(heard.stages.size(), 1u);
  EXPECT_EQ(heard.stages[0].first, "contours.upper");
  EXPECT_DOUBLE_EQ(heard.stages[0].second, 12.5);
}

TEST(JobEvents, MalformedLinesAreLoggedNotLost) {
  const Heard heard = dispatchAll({"stage read", "stage read 1.5x", "Segmentation fault"});
  EXPECT_TRUE(heard.stages.empty());
  ASSERT_EQ(heard.logs.size(), 3u);
  EXPECT_EQ(heard.logs[2], "analysis process: Segmentation fault");
}

TEST(JobExit, DescribesSignalsAndStatuses) {
  EXPECT_EQ(describe({true, 0, SIGKILL}), "killed by signal 9 (SIGKILL: out of memory?)");
  EXPECT_EQ(describe({true, 0, SIGSEGV}), "killed by signal 11 (SIGSEGV)");
  EXPECT_EQ(describe({false, 1, 0}), "exited with status 1");
}

TEST(JobRunner, RunsJobsOneAfterAnotherInOneProcess) {
  ShellRunner shell(kLoop + "echo \"log job $id in $$\" >&3; echo 'stage read 2' >&3; " + kDone);
  EXPECT_FALSE(shell.run(1));
  const pid_t pid = shell.runner.pid();
  EXPECT_GT(pid, 0);
  EXPECT_FALSE(shell.run(2));
  EXPECT_EQ(shell.runner.pid(), pid);
  const std::string in = " in " + std::to_string(pid);
  EXPECT_EQ(shell.lines, (std::vector<std::string>{"log job 1" + in, "stage read 2",
                                                   "log job 2" + in, "stage read 2"}));
}

TEST(JobRunner, ReportsTheSignalThatKilledItAndStartsAnewForTheNextJob) {
  ShellRunner shell(kLoop + "echo 'log before' >&3; [ $id = 1 ] && kill -SEGV $$; " + kDone);
  const auto exit = shell.run(1);
  ASSERT_TRUE(exit);
  EXPECT_TRUE(exit->signalled);
  EXPECT_EQ(exit->signal, SIGSEGV);
  EXPECT_EQ(shell.runner.pid(), -1);
  EXPECT_FALSE(shell.run(2));
  EXPECT_EQ(shell.lines, (std::vector<std::string>{"log before", "log before"}));
}

TEST(JobRunner, AProcessThatDiedIdleIsReplacedWithoutFailingTheJob) {
  ShellRunner shell("read id; echo \"start $id\" >&3; echo \"done $id\" >&3; exit 3");
  EXPECT_FALSE(shell.run(1));
  EXPECT_FALSE(shell.run(2));
}

TEST(JobRunner, AStopRequestSendsSigterm) {
  // The server blocks SIGTERM in its threads; the child must get it unblocked.
  sigset_t term;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  sigset_t before;
  pthread_sigmask(SIG_BLOCK, &term, &before);
  ShellRunner shell("trap 'stop=1' TERM; " + kLoop +
                    "echo 'log ready' >&3; while [ -z \"$stop\" ]; do sleep 0.01; done; "
                    "echo 'log stopping' >&3; " +
                    kDone);
  const auto exit = shell.run(1, [&] { return !shell.lines.empty(); });
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  EXPECT_FALSE(exit);
  EXPECT_EQ(shell.lines, (std::vector<std::string>{"log ready", "log stopping"}));
}

TEST(JobRunner, TheProcessInheritsNoDescriptorAboveItsEventsPipe) {
  // Inheritable, like a socket without close-on-exec; high, so the shell cannot reuse it.
  const int extra = ::fcntl(2, F_DUPFD, 50);
  ASSERT_GE(extra, 50);
  ShellRunner shell(kLoop + "for fd in /proc/self/fd/*; do echo \"log ${fd##*/}\" >&3; done; " +
                    kDone);
  EXPECT_FALSE(shell.run(1));
  ::close(extra);
  const auto& lines = shell.lines;
  EXPECT_NE(std::find(lines.begin(), lines.end(), "log 3"), lines.end());
  EXPECT_EQ(std::find(lines.begin(), lines.end(), "log " + std::to_string(extra)), lines.end());
}

TEST(JobRunner, ASilentProcessIsKilledAfterTheHeartbeatTimeout) {
  JobRunner runner({"/bin/sh", "-c", kLoop + "while :; do sleep 0.1; done; done"});
  RunLimits limits;
  limits.heartbeat_timeout = std::chrono::seconds(1);
  const auto exit = runner.run(
      1, [](std::string_view) {}, [] { return false; }, limits);
  ASSERT_TRUE(exit);
  EXPECT_TRUE(exit->unresponsive);
  EXPECT_EQ(describe(*exit), "sent no heartbeat for 1 s (stopped or wedged) and was killed");
}

TEST(JobRunner, HeartbeatsKeepALongJobAliveAndAreNotHandedOn) {
  ShellRunner shell(kLoop + "for i in 1 2 3 4 5 6; do echo beat >&3; sleep 0.3; done; " + kDone);
  RunLimits limits;
  limits.heartbeat_timeout = std::chrono::seconds(1);
  EXPECT_FALSE(shell.runner.run(
      1, [&](std::string_view line) { shell.lines.emplace_back(line); }, [] { return false; },
      limits));
  EXPECT_TRUE(shell.lines.empty());
}

TEST(JobRunner, ACancelKillsTheProcess) {
  JobRunner runner({"/bin/sh", "-c", kLoop + "while :; do echo beat >&3; sleep 0.1; done; done"});
  RunLimits limits;
  limits.cancel_requested = [] { return true; };
  const auto exit = runner.run(
      1, [](std::string_view) {}, [] { return false; }, limits);
  ASSERT_TRUE(exit);
  EXPECT_TRUE(exit->cancelled);
  EXPECT_EQ(exit->signal, SIGKILL);
}

TEST(JobRunner, AMissingExecutableThrows) {
  JobRunner runner({"/nonexistent/towerscan"});
  EXPECT_THROW(runner.run(
                   1, [](std::string_view) {}, [] { return false; }),
               std::runtime_error);
}

}  // namespace
}  // namespace towerscan::server
