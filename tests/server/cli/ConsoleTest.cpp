#include "server/cli/Console.h"

#include "engine/io/PlyWriter.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <vector>

namespace towerscan::server {
namespace {

// What a Progress wrote into a temporary file.
class Capture {
 public:
  Capture() : file_(std::tmpfile()) {}
  ~Capture() { std::fclose(file_); }
  Capture(const Capture&) = delete;
  Capture& operator=(const Capture&) = delete;
  [[nodiscard]] std::FILE* file() const { return file_; }
  [[nodiscard]] std::string text() const {
    std::fflush(file_);
    std::rewind(file_);
    std::string out;
    for (int c = std::fgetc(file_); c != EOF; c = std::fgetc(file_)) out += static_cast<char>(c);
    return out;
  }

 private:
  std::FILE* file_;
};

std::vector<std::string> linesOf(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(ConsoleTest, LinesOnAStageChangeOrEveryTenPercent) {
  Capture capture;
  {
    Progress progress("analyze", Verbosity::Normal, ProgressStyle::Lines, capture.file());
    progress.update("read", 0.0);
    progress.update("read", 0.05);  // same stage, same tenth: nothing
    progress.update("read", 0.12);
    progress.update("read", 0.19);
    progress.update("faces", 0.195);
    progress.update("faces", 1.0);
    progress.finish();
  }
  EXPECT_EQ(linesOf(capture.text()),
            (std::vector<std::string>{"[analyze] read 0 %", "[analyze] read 12 %",
                                      "[analyze] faces 19 %", "[analyze] faces 100 %"}));
}

TEST(ConsoleTest, PartsMapToTheirShareAndDoneEndsAStage) {
  Capture capture;
  Progress progress("check", Verbosity::Verbose, ProgressStyle::Lines, capture.file());
  const engine::ProgressFn upper = progress.part("upper scan", 0.0, 0.5);
  const engine::ProgressFn lower = progress.part("lower scan", 0.5, 1.0);
  EXPECT_TRUE(upper("faces", 0.5));
  EXPECT_TRUE(upper("done", 1.0));
  EXPECT_TRUE(lower("read", 0.0));
  EXPECT_TRUE(lower("corners", 2.0));  // clamped
  progress.finish();
  const auto lines = linesOf(capture.text());
  ASSERT_EQ(lines.size(), 6U) << capture.text();
  EXPECT_EQ(lines[0], "[check] upper scan: faces 25 %");
  EXPECT_EQ(lines[1].rfind("[check] upper scan: faces took ", 0), 0U) << lines[1];
  EXPECT_EQ(lines[2], "[check] lower scan: read 50 %");
  EXPECT_EQ(lines[3].rfind("[check] lower scan: read took ", 0), 0U) << lines[3];
  EXPECT_EQ(lines[4], "[check] lower scan: corners 100 %");
  EXPECT_EQ(lines[5].rfind("[check] lower scan: corners took ", 0), 0U) << lines[5];
}

TEST(ConsoleTest, QuietWritesNothingAndNormalTakesNoNotes) {
  Capture quiet;
  {
    Progress progress("analyze", Verbosity::Quiet, quiet.file());
    progress.update("read", 0.0);
    progress.note("warning: x");
    progress.update("faces", 0.5);
    progress.finish();
  }
  EXPECT_EQ(quiet.text(), "");
  Capture normal;
  {
    Progress progress("analyze", Verbosity::Normal, ProgressStyle::Lines, normal.file());
    progress.update("read", 0.0);
    progress.note("warning: x");
    progress.finish();
  }
  EXPECT_EQ(normal.text(), "[analyze] read 0 %\n");
}

TEST(ConsoleTest, TheBarRedrawsInPlaceOnStagesAndAtMostTenTimesASecondAndIsClearedAtTheEnd) {
  Capture capture;
  const auto start = std::chrono::steady_clock::now();
  {
    Progress progress("analyze", Verbosity::Normal, ProgressStyle::Bar, capture.file());
    for (int i = 0; i <= 20000; ++i) progress.update(i < 10000 ? "read" : "faces", i / 20000.0);
    progress.finish();
  }
  const double elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const std::string text = capture.text();
  EXPECT_EQ(text.find('\n'), std::string::npos) << "a bar never starts a new line";
  EXPECT_EQ(text.rfind("[analyze] [", 1), 1U) << text;
  const auto draws = std::count(text.begin(), text.end(), '\r') - 1;  // the last one clears
  EXPECT_GE(draws, 2);                                                // both stages
  EXPECT_NE(text.find("% faces"), std::string::npos);
  EXPECT_LE(static_cast<double>(draws), 2.0 + elapsed_ms / 100.0) << text;
  EXPECT_EQ(text.substr(text.size() - 4), "\r\x1b[K");
}

// A synthetic scan that analyses in a few seconds, made once.
const std::filesystem::path& scan() {
  static const auto dir = std::make_unique<testing::TempDir>();
  static const std::filesystem::path path = [] {
    const auto run = testing::runTowerscan("synth " + (dir->path() / "pair").string() +
                                           " --points 200000 --seed 1 --quiet");
    if (run.exit_code != 0) throw std::runtime_error("synth failed: " + run.out);
    return dir->path() / "pair" / "upper.ply";
  }();
  return path;
}

TEST(ConsoleTest, AnalyzeWritesPlainLinesWhenStderrIsAFileAndNoneWhenQuiet) {
  testing::TempDir dir;
  const auto err = dir / "stderr.txt";
  const auto run = testing::runTowerscan("analyze " + scan().string() + " --json", err.string());
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_TRUE(nlohmann::json::parse(run.out, nullptr, false).is_object())
      << "stdout must be the JSON report alone";
  const std::string lines = testing::readFile(err);
  EXPECT_EQ(lines.find('\r'), std::string::npos);
  EXPECT_NE(lines.find("[analyze] read 0 %\n"), std::string::npos) << lines;
  EXPECT_NE(lines.find("[analyze] preprocess 10 %\n"), std::string::npos) << lines;
  EXPECT_NE(lines.find("[analyze] faces "), std::string::npos) << lines;
  EXPECT_EQ(lines.find(" took "), std::string::npos) << "stage times only when verbose";

  const auto quiet =
      testing::runTowerscan("-q analyze " + scan().string() + " --json", err.string());
  ASSERT_EQ(quiet.exit_code, 0);
  EXPECT_TRUE(nlohmann::json::parse(quiet.out, nullptr, false).is_object());
  EXPECT_EQ(testing::readFile(err).find("[analyze]"), std::string::npos) << testing::readFile(err);
}

TEST(ConsoleTest, VerboseAfterTheCommandTimesEachStageAndBothTogetherAreBadUsage) {
  testing::TempDir dir;
  const auto err = dir / "stderr.txt";
  const auto run = testing::runTowerscan("analyze " + scan().string() + " --verbose", err.string());
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_NE(run.out.find("upper face:"), std::string::npos) << run.out;
  const std::string lines = testing::readFile(err);
  EXPECT_NE(lines.find(" points (ply)\n"), std::string::npos) << lines;
  EXPECT_NE(lines.find("[analyze] preprocess took "), std::string::npos) << lines;
  EXPECT_NE(lines.find("[analyze] warning: "), std::string::npos) << lines;
  EXPECT_EQ(testing::runTowerscan("-q analyze " + scan().string() + " -v").exit_code, 2);
}

TEST(ConsoleTest, InfoShowsTheReadOnlyOfBigFiles) {
  testing::TempDir dir;
  engine::Cloud cloud;
  for (int i = 0; i < 3000000; ++i) {  // 36 MB of binary PLY
    cloud.points.emplace_back(static_cast<float>(i % 2000), static_cast<float>(i / 2000), 0.0f);
  }
  engine::writePly(dir / "big.ply", cloud, {});
  const auto err = dir / "stderr.txt";
  ASSERT_EQ(testing::runTowerscan("info " + (dir / "big.ply").string(), err.string()).exit_code, 0);
  const std::string lines = testing::readFile(err);
  EXPECT_NE(lines.find("[info] read 0 %\n"), std::string::npos) << lines;
  EXPECT_NE(lines.find("[info] read 52 %\n"), std::string::npos) << lines;  // 6 x 262,144 points
  ASSERT_EQ(testing::runTowerscan("info " + scan().string(), err.string()).exit_code, 0);
  EXPECT_EQ(testing::readFile(err), "");
}

TEST(ConsoleTest, OnATerminalAnalyzeDrawsABarAndStdoutStaysClean) {
  testing::TempDir dir;
  const auto out = dir / "stdout.json";
  const std::string bin = testing::towerscanBinary().string();
  const std::string file = scan().string();
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  ASSERT_GE(pid, 0) << "forkpty failed";
  if (pid == 0) {
    // stdout to a file, stderr stays on the terminal.
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::execl(bin.c_str(), bin.c_str(), "analyze", file.c_str(), "--json", nullptr);
    ::_exit(127);
  }
  std::string terminal;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(master, buffer, sizeof buffer);
    if (n > 0) {
      terminal.append(buffer, static_cast<std::size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;  // EIO once the child has closed the terminal
    }
  }
  ::close(master);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << terminal;
  EXPECT_NE(terminal.find("\r[analyze] ["), std::string::npos) << terminal;
  EXPECT_NE(terminal.find(" % "), std::string::npos) << terminal;
  EXPECT_EQ(terminal.find("[analyze] read 0 %\r\n"), std::string::npos) << "no plain lines";
  EXPECT_TRUE(nlohmann::json::parse(testing::readFile(out), nullptr, false).is_object());
}

}  // namespace
}  // namespace towerscan::server
