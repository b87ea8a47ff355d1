#pragma once
/// What every HTTP handler gets: the options, the store and data dir, the hooks into the
/// server, and the one handler signature of the route table (api/Http.cpp).

#include "engine/pipeline/Analyze.h"
#include "service/Erection.h"
#include "storage/ResumableUploads.h"
#include "storage/ScanFiles.h"
#include "storage/Store.h"

#include <httplib.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace towerscan::api {

class Metrics;

struct ApiOptions {
  /// Bearer token every /api request must carry; empty: no authentication (loopback only).
  std::string token;
  /// Largest accepted upload, bytes (8 GiB).
  std::uint64_t max_upload_bytes = std::uint64_t{8} << 30;
  /// Uploads streamed at once; more answer 503 with Retry-After.
  int max_concurrent_uploads = 4;
  /// Below this many free bytes on the data dir, uploads answer 507 and /readyz 503 (1 GiB).
  std::uint64_t min_free_bytes = std::uint64_t{1} << 30;
  /// After the first 30 s, an upload slower than this on average is cut off with 408, so a
  /// slow drip cannot hold a connection forever (16 KiB/s).
  std::uint64_t min_upload_bytes_per_s = 16 * 1024;
  /// Seconds an upload runs before min_upload_bytes_per_s applies (30).
  int upload_rate_grace_s = 30;
  /// The port the server listens on; without a token, a Host naming another port is
  /// refused (0: any port).
  int port = 0;
  /// Largest JSON request body, bytes (64 KiB).
  std::size_t max_json_bytes = 64 * 1024;
  /// Parameters of the analyses, echoed in assembly reports.
  engine::AnalysisParams analysis;
  /// The analyses' seed, echoed with them.
  engine::Execution execution;
  /// Tolerance of the checks of a tower without its own (ServeConfig), mm.
  double check_tolerance_mm = 10.0;
  /// Erection tolerances and shim limit of a tower without its own (ServeConfig).
  service::ErectionDefaults erection;
  /// Callback hosts or URL prefixes a tower's or scan's callback_url may name (empty:
  /// webhooks off, every callback_url is refused).
  std::vector<std::string> webhook_allow;
  /// The bytes all unfinished resumable uploads may announce together (64 GiB).
  std::uint64_t max_resumable_bytes = std::uint64_t{64} << 30;
};

/// One line of the request log.
struct RequestLog {
  std::string id;
  std::string method;
  std::string path;
  int status = 0;
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  double ms = 0.0;
  std::string remote;
};

/// What the handlers use. The store and the file store outlive the HTTP server.
struct ApiContext {
  storage::Store& store;
  /// Where scan files are stored (whichever backend).
  const storage::FileStore& data;
  ApiOptions options;
  /// Wakes the worker pool after a job was queued.
  std::function<void()> wake_workers;
  /// Receives one entry per answered request.
  std::function<void(const RequestLog&)> log_request;
  /// Receives internal failures (the client only sees "internal error").
  std::function<void(const std::string&)> log_error;
  /// Receives 503 and 507 answers' reasons (conditions of the site, not faults).
  std::function<void(const std::string&)> log_warning;
  std::atomic<int> active_uploads{0};
  /// Set as the server stops: a resumable PATCH then commits what it holds and ends, so that
  /// stopping does not wait for the rest of a long body.
  std::atomic<bool> stopping{false};
  /// Counts every answered request and serves GET /metrics; none: /metrics answers 404.
  Metrics* metrics = nullptr;
  /// The resumable uploads' records (api/TusRoutes.h); none: /api/v1/uploads answers 404.
  storage::ResumableUploads* resumable = nullptr;
};

/// Every route's handler. `body` reads the request body; on GET and DELETE it reads nothing.
using Handler = void (*)(const httplib::Request& req, httplib::Response& res,
                         const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
