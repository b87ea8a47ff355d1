#include "server/workers/WebhookDelivery.h"

#include "server/workers/Config.h"
#include "service/Webhooks.h"

#include <httplib.h>

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>

#include <chrono>
#include <random>

namespace towerscan::server {
namespace {

using Clock = std::chrono::system_clock;

// The host's first address, so that the connection goes where the check looked and a DNS
// answer changed between check and connect cannot redirect it; empty when it resolves to none.
std::string resolve(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found) != 0) return {};
  std::string address;
  for (const addrinfo* a = found; a != nullptr && address.empty(); a = a->ai_next) {
    char text[INET6_ADDRSTRLEN] = {};
    const void* raw =
        a->ai_family == AF_INET
            ? static_cast<const void*>(&reinterpret_cast<sockaddr_in*>(a->ai_addr)->sin_addr)
            : static_cast<const void*>(&reinterpret_cast<sockaddr_in6*>(a->ai_addr)->sin6_addr);
    if (::inet_ntop(a->ai_family, raw, text, sizeof text) != nullptr) address = text;
  }
  ::freeaddrinfo(found);
  return address;
}

struct Attempt {
  std::optional<std::int64_t> status;
  std::string error;  ///< empty: delivered
  bool retry = true;  ///< false: no later attempt can succeed
};

Attempt post(const storage::WebhookDeliveryRow& delivery, const WebhookOptions& options) {
  if (const std::string problem = service::callbackProblem(delivery.url, options.allow);
      !problem.empty()) {
    return {std::nullopt, "refused at delivery: " + problem, false};
  }
  std::string ignored;
  const service::CallbackUrl url = *service::parseCallbackUrl(delivery.url, ignored);
  const std::string address = resolve(url.host, url.port);
  if (address.empty()) return {std::nullopt, "cannot resolve " + url.host, true};
  const std::string host =
      url.host.find(':') != std::string::npos ? "[" + url.host + "]" : url.host;
  httplib::Client client(url.scheme + "://" + host + ":" + std::to_string(url.port));
  client.set_hostname_addr_map({{url.host, address}});
  client.set_follow_location(false);
  client.set_connection_timeout(options.timeout_s, 0);
  client.set_read_timeout(options.timeout_s, 0);
  client.set_write_timeout(options.timeout_s, 0);
  client.enable_server_certificate_verification(true);
  const std::string body = service::webhookBody(delivery);
  const std::string timestamp = std::to_string(
      std::chrono::duration_cast<std::chrono::seconds>(Clock::now().time_since_epoch()).count());
  const httplib::Headers headers = {
      {"User-Agent", "towerscan-webhooks"},
      {"X-Towerscan-Delivery", delivery.delivery_id},
      {"X-Towerscan-Event", delivery.type},
      {"X-Towerscan-Timestamp", timestamp},
      {"X-Towerscan-Signature", service::webhookSignature(options.secret, timestamp, body)}};
  const auto result = client.Post(url.target, headers, body, "application/json");
  if (!result) return {std::nullopt, "no answer: " + httplib::to_string(result.error()), true};
  if (result->status >= 200 && result->status < 300) return {result->status, {}, true};
  // A redirect is not followed: the allow-list was checked for this URL, not for another.
  return {result->status, "answered HTTP " + std::to_string(result->status), true};
}

}  // namespace

WebhookOptions webhookOptions(const ServeConfig& config,
                              std::function<void(const std::string&)> log) {
  WebhookOptions options;
  options.allow = config.webhook_allow;
  options.secret = config.webhook_secret;
  options.max_attempts = config.webhook_max_attempts;
  options.max_age_s = config.webhook_max_age_s;
  options.backoff_s = config.webhook_backoff_s;
  options.max_backoff_s = config.webhook_max_backoff_s;
  options.timeout_s = config.webhook_timeout_s;
  options.log = std::move(log);
  return options;
}

WebhookDelivery::WebhookDelivery(storage::Store& store, WebhookOptions options)
    : store_(store), options_(std::move(options)) {}

WebhookDelivery::~WebhookDelivery() {
  stop();
}

void WebhookDelivery::start() {
  if (options_.allow.empty() || thread_.joinable()) return;
  thread_ = std::thread([this] { loop(); });
}

void WebhookDelivery::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void WebhookDelivery::loop() {
  // Longer than an attempt can take, so a live node's claim never lapses under it.
  const auto lease = std::chrono::seconds(3 * options_.timeout_s + 30);
  while (!stopping_) {
    std::optional<storage::WebhookDeliveryRow> claimed;
    try {
      const auto now = Clock::now();
      claimed = store_.claimWebhookDelivery(service::utcText(now), service::utcText(now + lease));
    } catch (const std::exception& e) {
      if (options_.log) options_.log(std::string("webhooks: cannot read the outbox: ") + e.what());
    }
    if (claimed) {
      attempt(*claimed);
      continue;
    }
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, std::chrono::milliseconds(options_.poll_ms),
                   [this] { return stopping_.load(); });
  }
}

void WebhookDelivery::attempt(const storage::WebhookDeliveryRow& delivery) {
  const Attempt result = post(delivery, options_);
  storage::WebhookOutcome outcome;
  outcome.status = result.status;
  const std::string name = "webhook " + delivery.delivery_id + " (" + delivery.type + ")";
  if (result.error.empty()) {
    outcome.state = storage::DeliveryState::Delivered;
  } else {
    outcome.error = result.error;
    static thread_local std::mt19937_64 random{std::random_device{}()};
    const double jitter = std::uniform_real_distribution<double>(0.0, 1.0)(random);
    const auto delay = std::chrono::milliseconds(static_cast<std::int64_t>(
        1000.0 * service::backoffSeconds(delivery.attempts, options_.backoff_s,
                                         options_.max_backoff_s, jitter)));
    const auto next = Clock::now() + delay;
    const auto created = service::parseUtcText(delivery.created_at).value_or(Clock::now());
    const bool too_old =
        next - created >
        std::chrono::milliseconds(static_cast<std::int64_t>(1000.0 * options_.max_age_s));
    if (!result.retry || delivery.attempts >= options_.max_attempts || too_old) {
      outcome.state = storage::DeliveryState::Failed;
      if (result.retry) {
        outcome.error = result.error + "; gave up after " + std::to_string(delivery.attempts) +
                        " attempt(s)" + (too_old ? " (max age reached)" : "");
      }
    } else {
      outcome.state = storage::DeliveryState::Pending;
      outcome.next_attempt_at = service::utcText(next);
    }
  }
  try {
    if (!store_.finishWebhookDelivery(delivery, outcome) && options_.log) {
      options_.log(name + ": its claim lapsed; another node took it");
    }
  } catch (const std::exception& e) {
    // The claim lapses and the attempt is made again: at least once, never lost.
    if (options_.log) options_.log(name + ": cannot record the attempt: " + e.what());
  }
  if (options_.log && outcome.state != storage::DeliveryState::Delivered) {
    options_.log(name + " attempt " + std::to_string(delivery.attempts) + " to " + delivery.url +
                 ": " + *outcome.error +
                 (outcome.state == storage::DeliveryState::Failed ? " (failed)" : " (will retry)"));
  }
}

}  // namespace towerscan::server
