#pragma once
/// The command line's manners on stderr: the global --quiet and --verbose flags, and the
/// progress of long reads and stages (a live bar on a terminal, plain lines otherwise).
/// stdout carries only results, so `--json` output is never mixed with progress.

#include "engine/core/Progress.h"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>

namespace towerscan::server {

enum class Verbosity {
  Quiet,    ///< errors only
  Normal,   ///< progress
  Verbose,  ///< progress, each stage's time and the warnings as they come
};

/// Adds -q/--quiet and -v/--verbose to the main app (accepted before or after the subcommand:
/// call before registering the subcommands) and the exit codes to its help.
void addGlobalOptions(CLI::App& app);

/// Gives every subcommand without a footer one with the exit codes and the global options.
void addHelpFooters(CLI::App& app);

/// What the global flags of the main app ask for.
[[nodiscard]] Verbosity verbosity(const CLI::App& app);

enum class ProgressStyle {
  Bar,    ///< one line redrawn in place: on a stage change, else ≤ 10 times a second
  Lines,  ///< "[analyze] faces 10 %", on a stage change or every 10 %
  None,
};

/// Bar on a terminal, lines otherwise, none when quiet.
[[nodiscard]] ProgressStyle styleFor(Verbosity verbosity, std::FILE* out);

/// The progress of one command. Not thread-safe: use it from the thread that runs the
/// command (as engine::ProgressFn is called).
class Progress {
 public:
  /// `command` labels every line ("analyze"). Style from styleFor(verbosity, out).
  Progress(std::string command, Verbosity verbosity, std::FILE* out = stderr);
  Progress(std::string command, Verbosity verbosity, ProgressStyle style, std::FILE* out);
  /// Clears a bar, so that what follows starts on a clean line.
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// `stage` has reached `fraction` (0–1) of the command's whole work. In verbose mode a
  /// stage change also prints the time the previous stage took.
  void update(std::string_view stage, double fraction);
  /// A ProgressFn mapping [0, 1] to [from, to] of the whole, its stages named
  /// "`prefix`: stage" (or just "stage" when `prefix` is empty). Never cancels.
  [[nodiscard]] engine::ProgressFn part(std::string prefix, double from, double to);
  /// Verbose only: one line of its own ("[analyze] warning: ...").
  void note(const std::string& text);
  /// Ends the last stage (its time, when verbose) and clears a bar.
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  void draw(int percent);
  void clearBar();
  void endStage(Clock::time_point now);

  std::string command_;
  Verbosity verbosity_;
  ProgressStyle style_;
  std::FILE* out_;
  std::string stage_;
  Clock::time_point stage_start_;
  Clock::time_point last_draw_;
  int last_percent_ = -1;
  bool bar_shown_ = false;
};

}  // namespace towerscan::server
