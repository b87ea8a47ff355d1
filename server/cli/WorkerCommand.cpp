// `towerscan worker`: a worker node. It runs the analysis workers of `serve` (each job in a
// `towerscan run-job` child process, server/workers/) on the PostgreSQL queue that API nodes
// (`serve --workers 0`) fill, with the scan files in a data folder every node shares, and no
// HTTP. PostgreSQL only: with SQLite the records are one server's file, and that server runs
// its own jobs.

#include "server/cli/Commands.h"
#include "server/cli/SettingFlags.h"
#include "server/workers/Config.h"
#include "server/workers/WorkerPool.h"
#include "storage/DataLock.h"
#include "storage/ScanFiles.h"
#include "storage/SharedDirStore.h"
#include "storage/Store.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <pthread.h>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <thread>

namespace towerscan::server {
namespace {

struct WorkerFlags {
  Settings values;
  std::string config_file;
};

int work(const WorkerFlags& flags) {
  ServeConfig config;
  try {
    config = resolveSettings(flags.values, flags.config_file);
  } catch (const ConfigError& e) {
    std::cerr << "towerscan worker: " << e.what() << "\n";
    return kExitUsage;
  }
  if (config.database_url.empty()) {
    std::cerr << "towerscan worker: needs --database postgresql://… (or TOWERSCAN_DATABASE_URL): "
                 "worker nodes share the job queue with the API nodes in PostgreSQL; with SQLite "
                 "the records are one server's file, and `towerscan serve --workers N` runs its "
                 "jobs itself\n";
    return kExitUsage;
  }
  if (config.workers == 0) {
    std::cerr << "towerscan worker: workers: a worker node runs at least 1\n";
    return kExitUsage;
  }

  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  // The analysis processes get the URL (it may hold a password) through the environment.
  ::setenv("TOWERSCAN_DATABASE_URL", config.database_url.c_str(), 1);

  const bool json = config.log_format == "json";
  const auto logger = spdlog::stderr_logger_mt("towerscan-worker");
  logger->set_pattern(json ? R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l","msg":%v})"
                           : "%Y-%m-%dT%H:%M:%S.%eZ [%l] %v",
                      spdlog::pattern_time_type::utc);
  logger->flush_on(spdlog::level::info);
  const auto log = [&](spdlog::level::level_enum level, const std::string& text) {
    logger->log(level, json ? nlohmann::json(text).dump(-1, ' ', false,
                                                        nlohmann::json::error_handler_t::replace)
                            : text);
  };
  int exit_code = kExitOk;
  try {
    // Shared with the other nodes; a SQLite server's folder refuses it.
    storage::DataLock lock(config.data_dir, storage::DataLock::Mode::Shared);
    lock.share();  // a worker never sweeps
    const storage::DataDir data(config.data_dir);
    const std::unique_ptr<storage::Store> store =
        storage::openStore(config.database_url, data.databasePath());
    WorkerOptions options =
        workerOptions(config, std::filesystem::absolute(data.root()).string(),
                      std::make_shared<const storage::SharedDirStore>(config.data_dir));
    options.log = [&](const std::string& line) { log(spdlog::level::info, line); };
    WorkerPool pool(*store, options);
    pool.start();
    std::cout << "towerscan: worker node running " << config.workers << " worker(s)" << std::endl;
    log(spdlog::level::info, "worker node: " + std::to_string(config.workers) + " worker(s) × " +
                                 std::to_string(config.threads_per_job) + " thread(s), data in " +
                                 data.root().string() + ", lease " +
                                 std::to_string(config.job_lease_s) + " s");
    int signal_number = 0;
    sigwait(&stop_signals, &signal_number);
    log(spdlog::level::info,
        std::string("received ") + (signal_number == SIGINT ? "SIGINT" : "SIGTERM") +
            ": stopping; running jobs return to the queue at their next stage boundary");
    pool.stop();
    log(spdlog::level::info, "stopped");
  } catch (const std::exception& e) {
    log(spdlog::level::err, std::string("cannot run the workers: ") + e.what());
    exit_code = kExitFailure;
  }
  spdlog::drop("towerscan-worker");
  return exit_code;
}

}  // namespace

void registerWorkerCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "worker", "a worker node: runs analysis jobs from PostgreSQL, no HTTP (see serve)");
  auto flags = std::make_shared<WorkerFlags>();
  auto settings = std::make_shared<SettingFlags>(command);
  settings->add("--database-url,--database", "database_url",
                "postgresql://… the API nodes use (TOWERSCAN_DATABASE_URL); required");
  settings->add("--data-dir", "data_dir", "the scan files, shared with every node (default ./var)");
  settings->add("--workers", "workers", "jobs run at once (default one per two cores)");
  settings->add("--threads-per-job", "threads_per_job",
                "engine threads per job (default cores / workers)");
  settings->addJobFlags();
  command->add_option("--config", flags->config_file, "config file: key = value lines or JSON");
  command->callback([flags, settings, &exit_code] {
    flags->values = settings->given();
    exit_code = work(*flags);
  });
}

}  // namespace towerscan::server
