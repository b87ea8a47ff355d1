#include "api/Http.h"
#include "api/Metrics.h"
#include "server/cli/Commands.h"
#include "server/cli/SettingFlags.h"
#include "server/workers/Config.h"
#include "server/workers/HttpThreads.h"
#include "server/workers/WebhookDelivery.h"
#include "server/workers/WorkerPool.h"
#include "storage/DataLock.h"
#include "storage/ResumableUploads.h"
#include "storage/ScanFiles.h"
#include "storage/SharedDirStore.h"
#include "storage/Store.h"

#include <httplib.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <pthread.h>
#include <sys/socket.h>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

namespace towerscan::server {
namespace {

struct ServeFlags {
  std::map<std::string, std::string> values;
  std::string config_file;
};

// Paths arrive decoded and may hold control characters: never let them split a log line.
std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", u);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out;
}

std::string jsonString(const std::string& text) {
  return nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// One logger for the whole service: text lines or one JSON object per line (stderr).
class ServiceLog {
 public:
  explicit ServiceLog(bool json) : json_(json) {
    logger_ = spdlog::stderr_logger_mt("towerscan-serve");
    if (json_) {
      logger_->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})",
                           spdlog::pattern_time_type::utc);
    } else {
      logger_->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ [%l] %v", spdlog::pattern_time_type::utc);
    }
    logger_->flush_on(spdlog::level::info);
  }
  ~ServiceLog() { spdlog::drop("towerscan-serve"); }
  ServiceLog(const ServiceLog&) = delete;
  ServiceLog& operator=(const ServiceLog&) = delete;

  void info(const std::string& message) { write(spdlog::level::info, message); }
  void warn(const std::string& message) { write(spdlog::level::warn, message); }
  void error(const std::string& message) { write(spdlog::level::err, message); }

  void request(const api::RequestLog& r) {
    if (json_) {
      const nlohmann::json doc = {
          {"msg", "request"},         {"id", r.id},         {"method", r.method},
          {"path", r.path},           {"status", r.status}, {"bytes_in", r.bytes_in},
          {"bytes_out", r.bytes_out}, {"ms", r.ms},         {"remote", r.remote}};
      const std::string text = doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      logger_->info(text.substr(1, text.size() - 2));
    } else {
      logger_->info("{} {} {} in={}B out={}B {:.1f}ms id={} from={}", printable(r.method),
                    printable(r.path), r.status, r.bytes_in, r.bytes_out, r.ms, r.id, r.remote);
    }
  }

 private:
  void write(spdlog::level::level_enum level, const std::string& message) {
    logger_->log(level, json_ ? "\"msg\":" + jsonString(message) : message);
  }

  bool json_;
  std::shared_ptr<spdlog::logger> logger_;
};

int serve(const ServeFlags& flags) {
  ServeConfig config;
  try {
    config = resolveSettings(flags.values, flags.config_file);
  } catch (const ConfigError& e) {
    std::cerr << "towerscan serve: " << e.what() << "\n";
    return kExitUsage;
  }

  // Block the stop signals in every thread; one thread waits for them with sigwait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  // Past a file-size limit (RLIMIT_FSIZE) a write then fails with EFBIG, answered like a
  // full disk, instead of killing the server.
  std::signal(SIGXFSZ, SIG_IGN);

  // The analysis processes (run-job) open the same database; the URL may hold a password,
  // so it reaches them through the environment, not their command line. Set before any
  // thread starts.
  if (!config.database_url.empty())
    ::setenv("TOWERSCAN_DATABASE_URL", config.database_url.c_str(), 1);

  ServiceLog log(config.log_format == "json");
  try {
    // Nothing in the folder is touched before the lock and the port are ours: a second
    // server, or one whose port is taken, exits leaving the first one's uploads and jobs as
    // they were.
    // With PostgreSQL the folder is every node's (a shared lock); with SQLite this server's.
    const bool single_node = config.database_url.empty();
    storage::DataLock lock(config.data_dir, single_node ? storage::DataLock::Mode::Exclusive
                                                        : storage::DataLock::Mode::Shared);
    httplib::Server http;
    const auto http_threads = static_cast<std::size_t>(config.http_threads);
    const auto spare_threads = static_cast<std::size_t>(config.http_spare_threads);
    http.new_task_queue = [http_threads, spare_threads] {
      return new HttpThreads(http_threads, spare_threads);
    };
    http.set_read_timeout(config.timeout_s, 0);
    http.set_write_timeout(config.timeout_s, 0);
    // httplib writes headers and body separately; Nagle plus delayed ACKs would add 40 ms.
    http.set_tcp_nodelay(true);
    http.set_keep_alive_timeout(5);
    http.set_keep_alive_max_count(1000);
    // httplib listens with a backlog of 5: a burst of connections (50 pollers starting at
    // once) overflows it, and each dropped handshake waits 1 s for the SYN-ACK retransmit.
    // The socket is captured here and its backlog widened after binding.
    int listen_fd = -1;
    http.set_socket_options([&listen_fd](int sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
      listen_fd = sock;
    });
    const int port = config.port == 0
                         ? http.bind_to_any_port(config.bind)
                         : (http.bind_to_port(config.bind, config.port) ? config.port : -1);
    if (port < 0) {
      log.error("cannot listen on " + config.bind + ":" + std::to_string(config.port));
      return kExitFailure;
    }

    const storage::DataDir data(config.data_dir);
    const auto files = std::make_shared<const storage::SharedDirStore>(config.data_dir);
    // Safe beside other nodes: only this host's dead processes' staging files go.
    if (const int removed = files->removeAbandonedStaging()) {
      log.warn("removed " + std::to_string(removed) +
               " incomplete upload(s) left by a previous run");
    }
    storage::ResumableUploads resumable(data, config.upload_expiry_s);
    if (const int expired = resumable.sweep()) {
      log.info("removed " + std::to_string(expired) + " expired resumable upload(s)");
    }
    const std::unique_ptr<storage::Store> opened =
        storage::openStore(config.database_url, data.databasePath());
    storage::Store& store = *opened;
    if (const int rewritten = store.relativizeFilePaths()) {
      log.info("stored " + std::to_string(rewritten) +
               " scan file path(s) relative to the data folder");
    }
    // Under the database's write lock, so a file another node placed but has not yet
    // committed is never taken for an orphan.
    if (const int removed = store.removeOrphanScanFiles(*files)) {
      log.warn("removed " + std::to_string(removed) + " scan file(s) without a database row");
    }
    // Other nodes' jobs run on PostgreSQL: there a dead node's jobs are taken over when
    // their leases lapse.
    if (const int requeued = single_node ? store.requeueRunningJobs() : 0) {
      log.warn("re-queued " + std::to_string(requeued) +
               " job(s) that were running when the "
               "previous process stopped");
    }
    lock.share();  // the other nodes may start now

    api::Metrics metrics;
    WorkerOptions worker_options =
        workerOptions(config, std::filesystem::absolute(data.root()).string(), files);
    worker_options.log = [&log](const std::string& line) { log.info(line); };
    worker_options.stage_finished = [&metrics](std::string_view stage, double ms) {
      metrics.observeStage(stage, ms / 1000.0);
    };
    WorkerPool workers(store, worker_options);
    WebhookDelivery webhooks(
        store, webhookOptions(config, [&log](const std::string& line) { log.warn(line); }));

    api::ApiContext context{store,
                            *files,
                            {},
                            [&workers, &store] {
                              workers.wake();
                              store.notifyJobQueued();  // the other nodes' workers
                            },
                            [&log](const api::RequestLog& r) { log.request(r); },
                            [&log](const std::string& line) { log.error(line); },
                            [&log](const std::string& line) { log.warn(line); }};
    context.metrics = &metrics;
    context.resumable = &resumable;
    context.options.max_resumable_bytes = config.max_resumable_bytes;
    context.options.port = port;
    context.options.token = config.token;
    context.options.max_upload_bytes = config.max_upload_bytes;
    context.options.max_concurrent_uploads = config.max_concurrent_uploads;
    context.options.min_free_bytes = config.min_free_bytes;
    context.options.min_upload_bytes_per_s = config.min_upload_bytes_per_s;
    context.options.upload_rate_grace_s = config.upload_rate_grace_s;
    context.options.analysis = worker_options.analysis;
    context.options.execution = worker_options.execution;
    context.options.check_tolerance_mm = config.check_tolerance_mm;
    context.options.erection = worker_options.erection;
    context.options.webhook_allow = config.webhook_allow;
    api::mountApi(http, context);

    if (::listen(listen_fd, SOMAXCONN) != 0) {
      log.warn("cannot widen the listen backlog; bursts of new connections may stall");
    }
    workers.start();
    webhooks.start();
    const std::string host =
        config.bind.find(':') != std::string::npos ? "[" + config.bind + "]" : config.bind;
    std::cout << "towerscan: listening on http://" << host << ":" << port << std::endl;
    log.info("listening on http://" + host + ":" + std::to_string(port) + ", data in " +
             data.root().string() + (config.database_url.empty() ? "" : ", records in PostgreSQL") +
             ", " + std::to_string(config.workers) + " worker(s) × " +
             std::to_string(config.threads_per_job) + " thread(s)");
    if (config.token.empty()) {
      log.warn(
          "no token set: serving 127.0.0.1 only, without authentication; set "
          "TOWERSCAN_TOKEN (or --token-file) to require a token and allow other hosts");
    }

    std::atomic<bool> stopping{false};
    std::thread signal_waiter([&] {
      int signal_number = 0;
      sigwait(&stop_signals, &signal_number);
      if (!stopping.exchange(true)) {
        log.info(std::string("received ") + (signal_number == SIGINT ? "SIGINT" : "SIGTERM") +
                 ": stopping; running jobs return to the queue at their next stage boundary");
      }
      context.stopping = true;
      http.stop();
    });
    // Expired resumable uploads give their space back within a minute, with or without traffic.
    std::mutex sweep_mutex;
    std::condition_variable sweep_wake;
    bool sweep_done = false;
    std::thread sweeper([&] {
      std::unique_lock sleep(sweep_mutex);
      while (!sweep_wake.wait_for(sleep, std::chrono::minutes(1), [&] { return sweep_done; })) {
        if (const int expired = resumable.sweep()) {
          log.info("removed " + std::to_string(expired) + " expired resumable upload(s)");
        }
      }
    });
    http.listen_after_bind();
    if (!stopping.exchange(true)) pthread_kill(signal_waiter.native_handle(), SIGTERM);
    signal_waiter.join();
    {
      const std::lock_guard stop(sweep_mutex);
      sweep_done = true;
    }
    sweep_wake.notify_one();
    sweeper.join();
    workers.stop();
    webhooks.stop();
    log.info("stopped");
  } catch (const std::exception& e) {
    log.error(std::string("cannot serve: ") + e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void registerServeCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand(
      "serve", "the HTTP service: uploads, job queue, analyses and assembly checks");
  auto flags = std::make_shared<ServeFlags>();
  auto settings = std::make_shared<SettingFlags>(command);
  const auto add = [&](const std::string& flag, const std::string& key, const std::string& help) {
    settings->add(flag, key, help);
  };
  add("--port", "port", "TCP port, 0 picks a free one (default 8080; TOWERSCAN_PORT)");
  add("--bind", "bind", "listening address (default 127.0.0.1; others need a token)");
  add("--data-dir", "data_dir", "database and scan files (default ./var)");
  add("--database-url,--database", "database_url",
      "postgresql://… keeps the records in PostgreSQL (TOWERSCAN_DATABASE_URL; default SQLite "
      "in the data dir)");
  add("--workers", "workers",
      "jobs run at once (default one per two cores); 0: an API node, the jobs run on "
      "`towerscan worker` nodes (PostgreSQL only)");
  add("--threads-per-job", "threads_per_job", "engine threads per job (default cores / workers)");
  add("--token", "token", "bearer token clients must send (TOWERSCAN_TOKEN)");
  add("--token-file", "token_file", "file holding the bearer token");
  add("--max-upload-bytes", "max_upload_bytes", "largest upload (default 8 GiB)");
  add("--max-concurrent-uploads", "max_concurrent_uploads", "uploads at once (default 4)");
  add("--min-free-bytes", "min_free_bytes", "refuse uploads below this free disk (default 1 GiB)");
  add("--min-upload-bytes-per-s", "min_upload_bytes_per_s",
      "cut off uploads slower than this after 30 s (default 16384)");
  add("--upload-rate-grace-s", "upload_rate_grace_s",
      "seconds before the upload rate limit applies (default 30)");
  add("--upload-expiry-s", "upload_expiry_s",
      "seconds a resumable upload (POST /api/v1/uploads) is kept (default 86400)");
  add("--max-resumable-bytes", "max_resumable_bytes",
      "bytes all unfinished resumable uploads may announce together (default 64 GiB)");
  add("--http-threads", "http_threads", "HTTP connection threads (default 64)");
  add("--http-spare-threads", "http_spare_threads",
      "threads started when every HTTP thread is busy, ended when idle (default 256)");
  add("--timeout-s", "timeout_s", "socket read/write timeout, seconds (default 30)");
  settings->addJobFlags();
  add("--erection-verticality-ratio", "erection_verticality_ratio",
      "verticality H/n of a tower's erection without its own: n (default 4000)");
  add("--erection-verticality-mm", "erection_verticality_mm",
      "a fixed verticality bound instead of H/n, mm (default: none)");
  add("--erection-corner-step-mm", "erection_corner_step_mm",
      "largest corner step of an erection joint, mm (default 3)");
  add("--erection-min-contact-ratio", "erection_min_contact_ratio",
      "smallest contact ratio of an erection joint (default 0.5)");
  add("--erection-max-shim-mm", "erection_max_shim_mm",
      "thickest shim an erection correction may give, mm (default 6)");
  add("--webhook-allow", "webhook_allow",
      "callback hosts (host, host:port) or URL prefixes webhooks may reach, separated by spaces "
      "or commas (default none: webhooks off)");
  add("--webhook-secret", "webhook_secret",
      "HMAC-SHA256 key of the webhook signature (better TOWERSCAN_WEBHOOK_SECRET: a flag shows "
      "in ps)");
  add("--webhook-secret-file", "webhook_secret_file", "file holding the webhook secret");
  add("--webhook-max-attempts", "webhook_max_attempts",
      "attempts of a webhook delivery before it fails (default 12)");
  add("--webhook-max-age-s", "webhook_max_age_s",
      "age after which a webhook delivery is no longer retried, seconds (default 86400)");
  add("--webhook-backoff-s", "webhook_backoff_s",
      "delay before a webhook's first retry, doubled each time, seconds (default 10)");
  add("--webhook-max-backoff-s", "webhook_max_backoff_s",
      "longest delay between two webhook attempts, seconds (default 3600)");
  add("--webhook-timeout-s", "webhook_timeout_s",
      "connect, read and write timeout of one webhook attempt, seconds (default 10)");
  command->add_option("--config", flags->config_file, "config file: key = value lines or JSON");
  command->callback([flags, settings, &exit_code] {
    flags->values = settings->given();
    exit_code = serve(*flags);
  });
}

}  // namespace towerscan::server
