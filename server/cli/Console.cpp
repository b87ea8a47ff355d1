#include "server/cli/Console.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace towerscan::server {
namespace {

constexpr std::string_view kGlobalHelp =
    "Global options of info, synth, analyze and check (before or after the command): -q/--quiet: "
    "errors only on stderr; "
    "-v/--verbose: each stage's time and the warnings as they come. Progress goes to stderr, "
    "results to stdout.";
constexpr int kBarWidth = 30;
constexpr auto kBarInterval = std::chrono::milliseconds(100);

}  // namespace

void addGlobalOptions(CLI::App& app) {
  auto* quiet =
      app.add_flag("-q,--quiet")->description("no progress or warnings on stderr, only errors");
  app.add_flag("-v,--verbose")
      ->description("each stage's time and the warnings on stderr as they come")
      ->excludes(quiet);
  // Subcommands inherit this: flags they do not know go to the main app.
  app.fallthrough();
}

void addHelpFooters(CLI::App& app) {
  for (CLI::App* command : app.get_subcommands([](CLI::App*) { return true; })) {
    std::string footer = command->get_footer();
    if (!footer.empty()) footer += "\n";
    // `check` states its own exit codes (3 for out of tolerance).
    if (footer.find("Exit status") == std::string::npos) {
      footer += "Exit status: 0 ok, 1 failure, 2 bad usage.\n";
    }
    command->footer(footer + std::string(kGlobalHelp));
  }
  // Set after the subcommands, which would otherwise inherit it.
  app.footer(
      "Progress and warnings go to stderr (a bar on a terminal, plain lines otherwise); results "
      "to stdout.\nExit status: 0 ok; 1 failure (the message names the stage and the reason); 2 "
      "bad usage; 3 `check` found a corner error beyond the tolerance.");
}

Verbosity verbosity(const CLI::App& app) {
  if (app.get_option("--quiet")->count() > 0) return Verbosity::Quiet;
  if (app.get_option("--verbose")->count() > 0) return Verbosity::Verbose;
  return Verbosity::Normal;
}

ProgressStyle styleFor(Verbosity verbosity, std::FILE* out) {
  if (verbosity == Verbosity::Quiet) return ProgressStyle::None;
  return ::isatty(::fileno(out)) != 0 ? ProgressStyle::Bar : ProgressStyle::Lines;
}

Progress::Progress(std::string command, Verbosity verbosity, std::FILE* out)
    : Progress(std::move(command), verbosity, styleFor(verbosity, out), out) {}

Progress::Progress(std::string command, Verbosity verbosity, ProgressStyle style, std::FILE* out)
    : command_(std::move(command)), verbosity_(verbosity), style_(style), out_(out) {}

Progress::~Progress() {
  clearBar();
}

void Progress::update(std::string_view stage, double fraction) {
  const auto now = Clock::now();
  const int percent = static_cast<int>(std::floor(100.0 * std::clamp(fraction, 0.0, 1.0) + 1e-9));
  const bool changed = stage != stage_;
  if (changed) {
    endStage(now);
    stage_ = stage;
    stage_start_ = now;
  }
  switch (style_) {
    case ProgressStyle::None:
      return;
    case ProgressStyle::Lines:
      if (changed || percent / 10 > last_percent_ / 10) {
        std::fprintf(out_, "[%s] %s %d %%\n", command_.c_str(), stage_.c_str(), percent);
        std::fflush(out_);
        last_percent_ = percent;
      }
      return;
    case ProgressStyle::Bar:
      // A new stage is drawn at once (a skipped one could stand for minutes); within a
      // stage, at most ten redraws a second.
      if (changed || !bar_shown_ || now - last_draw_ >= kBarInterval) {
        draw(percent);
        last_draw_ = now;
      }
      return;
  }
}

engine::ProgressFn Progress::part(std::string prefix, double from, double to) {
  return [this, prefix = std::move(prefix), from, to](std::string_view stage, double fraction) {
    // The engine's last report is no stage of its own.
    if (stage == "done") {
      endStage(Clock::now());
      stage_.clear();
      return true;
    }
    const double overall = from + (to - from) * std::clamp(fraction, 0.0, 1.0);
    update(prefix.empty() ? std::string(stage) : prefix + ": " + std::string(stage), overall);
    return true;
  };
}

void Progress::note(const std::string& text) {
  if (verbosity_ != Verbosity::Verbose) return;
  clearBar();
  std::fprintf(out_, "[%s] %s\n", command_.c_str(), text.c_str());
  std::fflush(out_);
}

void Progress::finish() {
  endStage(Clock::now());
  stage_.clear();
  clearBar();
}

void Progress::draw(int percent) {
  const int filled = percent * kBarWidth / 100;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(kBarWidth - filled), '.');
  // \x1b[K erases what a longer previous stage name left to the right.
  std::fprintf(out_, "\r[%s] [%s] %3d %% %s\x1b[K", command_.c_str(), bar.c_str(), percent,
               stage_.c_str());
  std::fflush(out_);
  bar_shown_ = true;
}

void Progress::clearBar() {
  if (!bar_shown_) return;
  std::fputs("\r\x1b[K", out_);
  std::fflush(out_);
  bar_shown_ = false;
}

void Progress::endStage(Clock::time_point now) {
  if (stage_.empty()) return;
  const double ms = std::chrono::duration<double, std::milli>(now - stage_start_).count();
  char text[64];
  std::snprintf(text, sizeof text, " took %.0f ms", ms);
  note(stage_ + text);
}

}  // namespace towerscan::server
