#pragma once
/// The webhook delivery loop (issue 19): one thread per server that claims the outbox's due
/// deliveries (Store::claimWebhookDelivery, once across nodes), POSTs each signed event to
/// its callback URL and records the outcome: delivered on a 2xx, else retried with backoff
/// and jitter until `max_attempts` or `max_age_s`, then failed.

#include "storage/Store.h"

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace towerscan::server {

struct ServeConfig;

struct WebhookOptions {
  /// Allowed callback hosts or URL prefixes (service::callbackProblem); empty: off.
  std::vector<std::string> allow;
  /// The HMAC key of the signature header.
  std::string secret;
  int max_attempts = 12;
  double max_age_s = 86400.0;
  /// The first retry's delay, and the longest, seconds.
  double backoff_s = 10.0;
  double max_backoff_s = 3600.0;
  /// Connect, read and write timeout of one attempt, seconds.
  int timeout_s = 10;
  /// How often the outbox is looked at when nothing wakes the loop, ms.
  int poll_ms = 500;
  std::function<void(const std::string&)> log;
};

/// The options of `serve`'s configuration, logging to `log`.
[[nodiscard]] WebhookOptions webhookOptions(const ServeConfig& config,
                                            std::function<void(const std::string&)> log);

/// Thread-safe: stop() may be called from any thread.
class WebhookDelivery {
 public:
  WebhookDelivery(storage::Store& store, WebhookOptions options);
  ~WebhookDelivery();
  WebhookDelivery(const WebhookDelivery&) = delete;
  WebhookDelivery& operator=(const WebhookDelivery&) = delete;

  /// Starts the thread (none when webhooks are off).
  void start();
  /// Ends after the attempt in flight (bounded by timeout_s); joins.
  void stop();

 private:
  void loop();
  /// One attempt at a claimed delivery, and its outcome written.
  void attempt(const storage::WebhookDeliveryRow& delivery);

  storage::Store& store_;
  WebhookOptions options_;
  std::atomic<bool> stopping_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::thread thread_;
};

}  // namespace towerscan::server
