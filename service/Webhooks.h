#pragma once
/// Webhooks (issue 19): which callback URLs the server may call (the allow-list), the
/// delivered document and its signature, the retry schedule, and the tower verdict event.
/// The job and check events are written by storage with their state change (the outbox);
/// server/workers/WebhookDelivery.h sends them.

#include "service/Erection.h"
#include "storage/Store.h"

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::service {

/// A callback URL taken apart: http or https, a host, a port (80/443 by default) and the
/// path with its query.
struct CallbackUrl {
  std::string scheme;
  std::string host;  ///< lower case; an IPv6 address without its brackets
  int port = 0;
  std::string target;  ///< "/…", "/" when the URL has no path
};

/// Parses `url`; nullopt with `problem` set when it is not an absolute http(s) URL without
/// user info or fragment, of at most 2000 printable ASCII characters.
[[nodiscard]] std::optional<CallbackUrl> parseCallbackUrl(const std::string& url,
                                                          std::string& problem);

/// Empty when `url` may be called: it parses and matches an entry of `allow`, a host
/// ("hooks.example", any port), a host and port ("127.0.0.1:9000") or a URL prefix
/// ("https://ci.example/hooks/", matched at a path boundary). Else the problem, naming it;
/// an empty `allow` means webhooks are off.
[[nodiscard]] std::string callbackProblem(const std::string& url,
                                          const std::vector<std::string>& allow);

/// The POSTed document: {"id", "type", "created_at", "data"}, the same bytes on every attempt.
[[nodiscard]] std::string webhookBody(const storage::WebhookDeliveryRow& delivery);

/// "sha256=" and the hex HMAC-SHA256 of `timestamp` "." `body` with `secret` (OpenSSL).
[[nodiscard]] std::string webhookSignature(const std::string& secret, const std::string& timestamp,
                                           const std::string& body);

/// Seconds before attempt `attempts` + 1 after `attempts` failed ones: base · 2^(attempts−1),
/// at most `cap_s`, times 0.5 + 0.5 · `jitter` (jitter in [0, 1]), so nodes and receivers
/// that failed together do not retry together.
[[nodiscard]] double backoffSeconds(std::int64_t attempts, double base_s, double cap_s,
                                    double jitter);

/// A time as the database writes it: 2026-12-22T06:11:10.123Z.
[[nodiscard]] std::string utcText(std::chrono::system_clock::time_point time);
/// The time of a utcText string; nullopt when it is not one.
[[nodiscard]] std::optional<std::chrono::system_clock::time_point> parseUtcText(
    const std::string& text);

/// Erects `tower` when it has a callback URL and stores its verdict, "pass" or "fail"; a
/// change queues tower.verdict_changed (Store::setTowerVerdict). A tower that cannot be erected
/// yet (fewer than two segments with an order) has no verdict. Returns whether it changed.
bool noteTowerVerdict(storage::Store& store, const std::string& tower,
                      const ErectionDefaults& defaults);

}  // namespace towerscan::service
