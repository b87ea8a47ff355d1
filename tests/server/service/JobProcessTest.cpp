#include "server/service/JobProcess.h"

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

ChildExit runShell(
    const std::string& script, std::vector<std::string>& lines,
    const std::function<bool()>& stop = [] { return false; }) {
  return runChild(
      {"/bin/sh", "-c", script}, [&](std::string_view line) { lines.emplace_back(line); }, stop);
}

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

TEST(RunChild, ReadsEventLinesAndTheExitStatus) {
  std::vector<std::string> lines;
  const ChildExit exit = runShell("echo 'log one' >&3; printf 'stage read 2' >&3; exit 4", lines);
  EXPECT_FALSE(exit.signalled);
  EXPECT_EQ(exit.code, 4);
  EXPECT_EQ(lines, (std::vector<std::string>{"log one", "stage read 2"}));
}

TEST(RunChild, ReportsTheSignalThatKilledTheChild) {
  std::vector<std::string> lines;
  const ChildExit exit = runShell("echo 'log before' >&3; kill -SEGV $$", lines);
  EXPECT_TRUE(exit.signalled);
  EXPECT_EQ(exit.signal, SIGSEGV);
  EXPECT_EQ(lines, std::vector<std::string>{"log before"});
}

TEST(RunChild, AStopRequestSendsSigterm) {
  // The server blocks SIGTERM in its threads; the child must get it unblocked.
  sigset_t term;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  sigset_t before;
  pthread_sigmask(SIG_BLOCK, &term, &before);
  std::vector<std::string> lines;
  const ChildExit exit = runShell(
      "trap 'echo \"log stopping\" >&3; exit 0' TERM; echo 'log ready' >&3; "
      "while :; do sleep 0.01; done",
      lines, [&] { return !lines.empty(); });
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  EXPECT_FALSE(exit.signalled);
  EXPECT_EQ(exit.code, 0);
  EXPECT_EQ(lines, (std::vector<std::string>{"log ready", "log stopping"}));
}

TEST(RunChild, TheChildInheritsNoDescriptorAboveItsEventsPipe) {
  // Inheritable, like a socket without close-on-exec; high, so the shell cannot reuse it.
  const int extra = ::fcntl(2, F_DUPFD, 50);
  ASSERT_GE(extra, 50);
  std::vector<std::string> lines;
  const ChildExit exit =
      runShell("for fd in /proc/self/fd/*; do echo \"log ${fd##*/}\" >&3; done", lines);
  ::close(extra);
  EXPECT_EQ(exit.code, 0);
  EXPECT_NE(std::find(lines.begin(), lines.end(), "log 3"), lines.end());
  EXPECT_EQ(std::find(lines.begin(), lines.end(), "log " + std::to_string(extra)), lines.end());
}

TEST(RunChild, AMissingExecutableThrows) {
  EXPECT_THROW(runChild(
                   {"/nonexistent/towerscan"}, [](std::string_view) {}, [] { return false; }),
               std::runtime_error);
}

}  // namespace
}  // namespace towerscan::server
