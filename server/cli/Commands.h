#pragma once
/// The `towerscan` subcommands. Each registers itself on the CLI11 app and, when
/// run, stores its exit code in `exit_code` (see ExitCode).

#include <CLI/CLI.hpp>

namespace towerscan::server {

/// Documented exit codes, so scripts can act on them.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,
  kExitUsage = 2,
  kExitOutOfTolerance = 3,  ///< `check`, `erect`: out of tolerance
};

void registerInfoCommand(CLI::App& app, int& exit_code);
void registerSynthCommand(CLI::App& app, int& exit_code);
void registerAnalyzeCommand(CLI::App& app, int& exit_code);
void registerCheckCommand(CLI::App& app, int& exit_code);
void registerErectCommand(CLI::App& app, int& exit_code);
void registerSynthTowerCommand(CLI::App& app, int& exit_code);
void registerServeCommand(CLI::App& app, int& exit_code);
/// A worker node: analysis workers on PostgreSQL, no HTTP.
void registerWorkerCommand(CLI::App& app, int& exit_code);
/// Internal, hidden from the help: the child process of one `serve` job.
void registerRunJobCommand(CLI::App& app, int& exit_code);

}  // namespace towerscan::server
