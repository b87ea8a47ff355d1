#include "service/Webhooks.h"

#include "engine/core/Error.h"

#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <ctime>

namespace towerscan::service {
namespace {

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// "host" or "host:port" (an IPv6 host in brackets) into its parts; false when malformed.
bool splitAuthority(const std::string& authority, std::string& host, std::optional<int>& port) {
  std::string rest;
  if (authority.starts_with("[")) {
    const auto close = authority.find(']');
    if (close == std::string::npos) return false;
    host = authority.substr(1, close - 1);
    rest = authority.substr(close + 1);
  } else {
    const auto colon = authority.find(':');
    host = authority.substr(0, colon);
    rest = colon == std::string::npos ? "" : authority.substr(colon);
  }
  if (host.empty()) return false;
  for (const char c : host) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != ':') {
      return false;
    }
  }
  host = lower(host);
  if (rest.empty()) return true;
  if (rest.size() < 2 || rest.size() > 6 || rest[0] != ':') return false;
  int value = 0;
  for (const char c : rest.substr(1)) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    value = value * 10 + (c - '0');
  }
  if (value < 1 || value > 65535) return false;
  port = value;
  return true;
}

// Whether the allow-list entry admits the URL.
bool admits(const std::string& entry, const std::string& url, const CallbackUrl& target) {
  if (entry.find("://") != std::string::npos) {
    const std::string prefix =
        lower(entry.substr(0, entry.find("://") + 3)) + entry.substr(entry.find("://") + 3);
    const std::string given =
        lower(url.substr(0, url.find("://") + 3)) + url.substr(url.find("://") + 3);
    if (!given.starts_with(prefix)) return false;
    // "https://ci.example" must not admit "https://ci.example.evil.com".
    if (given.size() == prefix.size() || prefix.ends_with("/")) return true;
    const char next = given[prefix.size()];
    return next == '/' || next == '?';
  }
  std::string host;
  std::optional<int> port;
  if (!splitAuthority(entry, host, port)) return false;
  return host == target.host && (!port || *port == target.port);
}

}  // namespace

std::optional<CallbackUrl> parseCallbackUrl(const std::string& url, std::string& problem) {
  if (url.empty() || url.size() > 2000) {
    problem = "callback_url must be 1 to 2000 characters";
    return std::nullopt;
  }
  for (const char c : url) {
    if (c < 0x21 || c > 0x7E) {
      problem = "callback_url must be printable ASCII without spaces (percent-encode the rest)";
      return std::nullopt;
    }
  }
  const auto scheme_end = url.find("://");
  CallbackUrl out;
  out.scheme = scheme_end == std::string::npos ? "" : lower(url.substr(0, scheme_end));
  if (out.scheme != "http" && out.scheme != "https") {
    problem = "callback_url must be an absolute http:// or https:// URL";
    return std::nullopt;
  }
  if (url.find('#') != std::string::npos) {
    problem = "callback_url must not have a fragment (#…)";
    return std::nullopt;
  }
  const auto authority_start = scheme_end + 3;
  const auto path_start = url.find_first_of("/?", authority_start);
  const std::string authority = url.substr(authority_start, path_start - authority_start);
  if (authority.find('@') != std::string::npos) {
    problem = "callback_url must not carry user info (user@host): put a secret in the path";
    return std::nullopt;
  }
  std::optional<int> port;
  if (!splitAuthority(authority, out.host, port)) {
    problem = "callback_url has no valid host[:port] after " + out.scheme + "://";
    return std::nullopt;
  }
  out.port = port.value_or(out.scheme == "https" ? 443 : 80);
  out.target = path_start == std::string::npos ? "/" : url.substr(path_start);
  if (out.target.starts_with("?")) out.target = "/" + out.target;
  return out;
}

std::string callbackProblem(const std::string& url, const std::vector<std::string>& allow) {
  if (allow.empty()) {
    return "webhooks are off on this server: it has no webhook_allow list of callback hosts";
  }
  std::string problem;
  const auto target = parseCallbackUrl(url, problem);
  if (!target) return problem;
  for (const auto& entry : allow) {
    if (admits(entry, url, *target)) return {};
  }
  return "callback_url: " + target->host + ":" + std::to_string(target->port) +
         " is not on the server's webhook allow-list (webhook_allow)";
}

std::string webhookBody(const storage::WebhookDeliveryRow& delivery) {
  const nlohmann::ordered_json doc = {{"id", delivery.delivery_id},
                                      {"type", delivery.type},
                                      {"created_at", delivery.created_at},
                                      {"data", nlohmann::ordered_json::parse(delivery.data_json)}};
  return doc.dump();
}

std::string webhookSignature(const std::string& secret, const std::string& timestamp,
                             const std::string& body) {
  const std::string message = timestamp + "." + body;
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (HMAC(EVP_sha256(), secret.data(), static_cast<int>(secret.size()),
           reinterpret_cast<const unsigned char*>(message.data()), message.size(), digest,
           &length) == nullptr) {
    throw std::runtime_error("HMAC-SHA256 failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "sha256=";
  for (unsigned int i = 0; i < length; ++i) {
    out += kHex[digest[i] >> 4];
    out += kHex[digest[i] & 15];
  }
  return out;
}

double backoffSeconds(std::int64_t attempts, double base_s, double cap_s, double jitter) {
  const double exponent = static_cast<double>(std::clamp<std::int64_t>(attempts - 1, 0, 60));
  const double delay = std::min(cap_s, base_s * std::exp2(exponent));
  return delay * (0.5 + 0.5 * std::clamp(jitter, 0.0, 1.0));
}

std::string utcText(std::chrono::system_clock::time_point time) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(time.time_since_epoch());
  const std::time_t seconds = static_cast<std::time_t>(ms.count() / 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[96];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms.count() % 1000));
  return text;
}

std::optional<std::chrono::system_clock::time_point> parseUtcText(const std::string& text) {
  std::tm tm{};
  int millis = 0;
  char zone = 0;
  if (text.size() != 24 ||
      std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d.%3d%c", &tm.tm_year, &tm.tm_mon,
                  &tm.tm_mday, &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &millis, &zone) != 8 ||
      zone != 'Z') {
    return std::nullopt;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return std::chrono::system_clock::from_time_t(timegm(&tm)) + std::chrono::milliseconds(millis);
}

bool noteTowerVerdict(storage::Store& store, const std::string& tower,
                      const ErectionDefaults& defaults) {
  if (!store.towerCallback(tower)) return false;
  std::string verdict;
  std::size_t segments = 0;
  try {
    const TowerErection erection = erectStoredTower(store, tower, defaults);
    verdict = erection.erection.pass ? "pass" : "fail";
    segments = erection.segments.size();
  } catch (const engine::Error&) {
    return false;  // not erectable yet: no verdict to report
  }
  return store.setTowerVerdict(tower, verdict, [&](const std::optional<std::string>& previous) {
    const nlohmann::ordered_json data = {
        {"tower", tower},
        {"verdict", verdict},
        {"previous", previous ? nlohmann::ordered_json(*previous) : nullptr},
        {"segments", segments}};
    return data.dump();
  });
}

}  // namespace towerscan::service
