#include "server/workers/Config.h"

#include "engine/core/Error.h"
#include "service/AnalysisParamTable.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace towerscan::server {
namespace {

std::string trim(std::string text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::string normaliseKey(std::string key) {
  std::replace(key.begin(), key.end(), '-', '_');
  std::transform(key.begin(), key.end(), key.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return key;
}

std::uint64_t parseUnsigned(const std::string& key, const std::string& text, std::uint64_t lo,
                            std::uint64_t hi) {
  try {
    std::size_t used = 0;
    const unsigned long long value = std::stoull(text, &used);
    if (used == text.size() && text.find('-') == std::string::npos && value >= lo && value <= hi) {
      return value;
    }
  } catch (const std::exception&) {
    // Reported below.
  }
  throw ConfigError(key + ": \"" + text + "\" is not an integer from " + std::to_string(lo) +
                    " to " + std::to_string(hi));
}

double parsePositive(const std::string& key, const std::string& text, double below) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size() && value > 0.0 && value < below) return value;
  } catch (const std::exception&) {
    // Reported below.
  }
  throw ConfigError(key + ": \"" + text + "\" is not a number above 0 and below " +
                    std::to_string(static_cast<long long>(below)));
}

double parseFraction(const std::string& key, const std::string& text) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size() && value >= 0.0 && value <= 1.0) return value;
  } catch (const std::exception&) {
    // Reported below.
  }
  throw ConfigError(key + ": \"" + text + "\" is not a number from 0 to 1");
}

int parseInt(const std::string& key, const std::string& text, int lo, int hi) {
  return static_cast<int>(
      parseUnsigned(key, text, static_cast<std::uint64_t>(lo), static_cast<std::uint64_t>(hi)));
}

// "faces.band_mm=4; contours.alpha_scales_mm=10,20" → each assignment, checked against the
// parameter table so that a typo stops the server at start rather than failing every job.
std::vector<std::string> analysisAssignments(const std::string& text) {
  std::vector<std::string> assignments;
  std::string spaced = text;
  std::replace(spaced.begin(), spaced.end(), ';', ' ');
  std::istringstream words(spaced);
  engine::AnalysisParams scratch;
  for (std::string word; words >> word;) {
    try {
      service::setAnalysisParam(scratch, word);
    } catch (const engine::Error& e) {
      throw ConfigError(std::string("analysis_params: ") + e.what());
    }
    assignments.push_back(word);
  }
  return assignments;
}

// The webhook_* keys. A secret is required once webhooks are on: an unsigned event could be
// forged by anyone who can reach the receiver.
template <typename Get>
void readWebhookSettings(const Get& get, ServeConfig& config) {
  if (const auto* v = get("webhook_allow")) {
    std::string spaced = *v;
    std::replace(spaced.begin(), spaced.end(), ',', ' ');
    std::istringstream words(spaced);
    for (std::string word; words >> word;) config.webhook_allow.push_back(word);
  }
  if (const auto* v = get("webhook_secret"); v && !v->empty()) {
    config.webhook_secret = *v;
  } else if (const auto* f = get("webhook_secret_file"); f && !f->empty()) {
    std::ifstream in(*f);
    if (!in) throw ConfigError("webhook_secret_file: " + *f + " cannot be read");
    std::stringstream buffer;
    buffer << in.rdbuf();
    config.webhook_secret = trim(buffer.str());
  }
  if (!config.webhook_allow.empty() && config.webhook_secret.size() < 16) {
    throw ConfigError(
        "webhook_secret: webhook_allow turns webhooks on, which needs a secret of at least 16 "
        "characters to sign them (TOWERSCAN_WEBHOOK_SECRET or webhook_secret_file)");
  }
  if (const auto* v = get("webhook_max_attempts")) {
    config.webhook_max_attempts = parseInt("webhook_max_attempts", *v, 1, 1000);
  }
  if (const auto* v = get("webhook_max_age_s")) {
    config.webhook_max_age_s = parsePositive("webhook_max_age_s", *v, 1e8);
  }
  if (const auto* v = get("webhook_backoff_s")) {
    config.webhook_backoff_s = parsePositive("webhook_backoff_s", *v, 1e6);
  }
  if (const auto* v = get("webhook_max_backoff_s")) {
    config.webhook_max_backoff_s = parsePositive("webhook_max_backoff_s", *v, 1e7);
  }
  if (const auto* v = get("webhook_timeout_s")) {
    config.webhook_timeout_s = parseInt("webhook_timeout_s", *v, 1, 600);
  }
}

}  // namespace

const std::map<std::string, std::string>& settingDescriptions() {
  static const std::map<std::string, std::string> keys = {
      {"port", "TCP port; 0 picks a free one"},
      {"bind", "listening address"},
      {"data_dir", "database and scan files"},
      {"database_url", "PostgreSQL URL for the records (default SQLite in data_dir)"},
      {"workers", "jobs run at once"},
      {"threads_per_job", "engine threads per job"},
      {"token", "bearer token"},
      {"token_file", "file holding the bearer token"},
      {"max_upload_bytes", "largest upload"},
      {"max_concurrent_uploads", "uploads streamed at once"},
      {"min_free_bytes", "free disk below which uploads are refused"},
      {"min_upload_bytes_per_s", "slowest accepted upload after 30 s"},
      {"upload_rate_grace_s", "seconds before the upload rate is checked"},
      {"upload_expiry_s", "seconds a resumable upload is kept"},
      {"max_resumable_bytes", "bytes all unfinished resumable uploads may announce together"},
      {"http_threads", "HTTP connection threads"},
      {"http_spare_threads", "threads started when every HTTP thread is busy"},
      {"timeout_s", "socket read/write timeout"},
      {"log_format", "text or json"},
      {"job_heartbeat_timeout_s", "silence after which a job's analysis process is killed"},
      {"job_lease_s", "lease of a running job; lapsed, another worker takes the job over"},
      {"job_attempts", "attempts of a job whose worker died, before it fails"},
      {"check_tolerance_mm", "tolerance of the automatic checks of towers without their own"},
      {"analysis_params", "analysis parameters, NAME=VALUE separated by spaces or ';'"},
      {"seed", "seed of the analyses' random stages"},
      {"erection_verticality_ratio", "verticality H/n of towers without their own: n"},
      {"erection_verticality_mm", "a fixed verticality bound instead of H/n, mm"},
      {"erection_corner_step_mm", "largest corner step of an erection joint, mm"},
      {"erection_min_contact_ratio", "smallest contact ratio of an erection joint (0 to 1)"},
      {"erection_max_shim_mm", "thickest shim an erection correction may give, mm"},
      {"webhook_allow", "callback hosts or URL prefixes webhooks may reach (empty: off)"},
      {"webhook_secret", "HMAC-SHA256 key of the webhook signature"},
      {"webhook_secret_file", "file holding the webhook secret"},
      {"webhook_max_attempts", "attempts of a webhook delivery before it fails"},
      {"webhook_max_age_s", "age after which a webhook delivery is no longer retried"},
      {"webhook_backoff_s", "delay before a webhook's first retry, doubled each time"},
      {"webhook_max_backoff_s", "longest delay between two webhook attempts"},
      {"webhook_timeout_s", "timeout of one webhook attempt"},
  };
  return keys;
}

Settings readConfigFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("config file " + path.string() + ": cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  Settings settings;
  const auto known = [&](const std::string& key, const std::string& where) {
    if (!settingDescriptions().count(key)) {
      throw ConfigError("config file " + path.string() + where + ": unknown setting \"" + key +
                        "\"");
    }
  };
  if (trim(text).starts_with("{")) {
    try {
      const auto doc = nlohmann::json::parse(text);
      if (!doc.is_object()) throw ConfigError("config file " + path.string() + ": not an object");
      for (const auto& [raw_key, value] : doc.items()) {
        const std::string key = normaliseKey(raw_key);
        known(key, "");
        settings[key] = value.is_string() ? value.get<std::string>() : value.dump();
      }
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError("config file " + path.string() + ": " + e.what());
    }
    return settings;
  }
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const std::string content = trim(line.substr(0, line.find('#')));
    if (content.empty()) continue;
    const auto eq = content.find('=');
    const std::string where = ":" + std::to_string(number);
    if (eq == std::string::npos) {
      throw ConfigError("config file " + path.string() + where + ": expected key = value");
    }
    const std::string key = normaliseKey(trim(content.substr(0, eq)));
    known(key, where);
    std::string value = trim(content.substr(eq + 1));
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') {
      value = value.substr(1, value.size() - 2);
    }
    settings[key] = value;
  }
  return settings;
}

Settings environmentSettings() {
  Settings settings;
  for (const auto& [key, description] : settingDescriptions()) {
    std::string name = "TOWERSCAN_" + key;
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    if (const char* value = std::getenv(name.c_str())) settings[key] = value;
  }
  return settings;
}

bool isLoopback(const std::string& address) {
  return address == "localhost" || address == "::1" || address.starts_with("127.");
}

ServeConfig resolveConfig(const Settings& file, const Settings& environment, const Settings& flags,
                          unsigned cores) {
  Settings merged = file;
  for (const auto& [k, v] : environment) merged[k] = v;
  for (const auto& [k, v] : flags) merged[k] = v;
  const auto get = [&](const std::string& key) -> const std::string* {
    const auto it = merged.find(key);
    return it == merged.end() ? nullptr : &it->second;
  };

  ServeConfig config;
  const int hardware = static_cast<int>(std::max(1u, cores));
  config.workers = std::max(1, hardware / 2);
  if (const auto* v = get("port")) config.port = parseInt("port", *v, 0, 65535);
  if (const auto* v = get("bind")) config.bind = *v;
  if (const auto* v = get("data_dir")) config.data_dir = *v;
  if (const auto* v = get("database_url"); v && !v->empty()) {
    if (!v->starts_with("postgresql://") && !v->starts_with("postgres://")) {
      throw ConfigError("database_url: expected postgresql://user@host:port/database");
    }
    config.database_url = *v;
  }
  // 0: an API node only (`serve`), the jobs run on `towerscan worker` nodes.
  if (const auto* v = get("workers")) config.workers = parseInt("workers", *v, 0, 256);
  config.threads_per_job = std::max(1, hardware / std::max(1, config.workers));
  if (const auto* v = get("threads_per_job")) {
    config.threads_per_job = parseInt("threads_per_job", *v, 1, 1024);
  }
  if (const auto* v = get("max_upload_bytes")) {
    config.max_upload_bytes = parseUnsigned("max_upload_bytes", *v, 1, std::uint64_t{1} << 50);
  }
  if (const auto* v = get("max_concurrent_uploads")) {
    config.max_concurrent_uploads = parseInt("max_concurrent_uploads", *v, 1, 1024);
  }
  if (const auto* v = get("min_free_bytes")) {
    config.min_free_bytes = parseUnsigned("min_free_bytes", *v, 0, std::uint64_t{1} << 50);
  }
  if (const auto* v = get("min_upload_bytes_per_s")) {
    config.min_upload_bytes_per_s =
        parseUnsigned("min_upload_bytes_per_s", *v, 0, std::uint64_t{1} << 40);
  }
  if (const auto* v = get("upload_rate_grace_s")) {
    config.upload_rate_grace_s = parseInt("upload_rate_grace_s", *v, 1, 3600);
  }
  if (const auto* v = get("upload_expiry_s")) {
    config.upload_expiry_s = parseInt("upload_expiry_s", *v, 1, 30 * 86400);
  }
  if (const auto* v = get("max_resumable_bytes")) {
    config.max_resumable_bytes =
        parseUnsigned("max_resumable_bytes", *v, 1, std::uint64_t{1} << 50);
  }
  if (const auto* v = get("http_threads"))
    config.http_threads = parseInt("http_threads", *v, 2, 4096);
  if (const auto* v = get("http_spare_threads")) {
    config.http_spare_threads = parseInt("http_spare_threads", *v, 0, 4096);
  }
  if (const auto* v = get("timeout_s")) config.timeout_s = parseInt("timeout_s", *v, 1, 3600);
  if (const auto* v = get("job_heartbeat_timeout_s")) {
    config.job_heartbeat_timeout_s = parseInt("job_heartbeat_timeout_s", *v, 2, 86400);
  }
  if (const auto* v = get("job_lease_s")) config.job_lease_s = parseInt("job_lease_s", *v, 2, 3600);
  if (const auto* v = get("job_attempts")) {
    config.job_attempts = parseInt("job_attempts", *v, 1, 100);
  }
  if (const auto* v = get("check_tolerance_mm")) {
    config.check_tolerance_mm = parsePositive("check_tolerance_mm", *v, 1e6);
  }
  if (const auto* v = get("analysis_params")) config.analysis_params = analysisAssignments(*v);
  if (const auto* v = get("seed")) {
    config.seed = parseUnsigned("seed", *v, 0, std::numeric_limits<std::uint64_t>::max());
  }
  if (const auto* v = get("erection_verticality_ratio")) {
    config.erection_verticality_ratio = parsePositive("erection_verticality_ratio", *v, 1e7);
  }
  if (const auto* v = get("erection_verticality_mm")) {
    config.erection_verticality_mm = parsePositive("erection_verticality_mm", *v, 1e6);
  }
  if (const auto* v = get("erection_corner_step_mm")) {
    config.erection_corner_step_mm = parsePositive("erection_corner_step_mm", *v, 1e6);
  }
  if (const auto* v = get("erection_min_contact_ratio")) {
    config.erection_min_contact_ratio = parseFraction("erection_min_contact_ratio", *v);
  }
  if (const auto* v = get("erection_max_shim_mm")) {
    config.erection_max_shim_mm = parsePositive("erection_max_shim_mm", *v, 1e3);
  }
  readWebhookSettings(get, config);
  if (const auto* v = get("log_format")) {
    if (*v != "text" && *v != "json") throw ConfigError("log_format: must be text or json");
    config.log_format = *v;
  }
  if (const auto* v = get("token"); v && !v->empty()) {
    config.token = *v;
  } else if (const auto* f = get("token_file"); f && !f->empty()) {
    std::ifstream in(*f);
    if (!in) throw ConfigError("token_file: " + *f + " cannot be read");
    std::stringstream buffer;
    buffer << in.rdbuf();
    config.token = trim(buffer.str());
    if (config.token.empty()) throw ConfigError("token_file: " + *f + " is empty");
  }
  for (const char c : config.token) {
    if (c < 0x21 || c > 0x7E) throw ConfigError("token: only printable ASCII without spaces");
  }
  if (config.workers == 0 && config.database_url.empty()) {
    throw ConfigError(
        "workers: 0 makes an API node whose jobs run on `towerscan worker` nodes, which need "
        "database_url (PostgreSQL); with SQLite the server runs its own jobs (--workers 1 or "
        "more)");
  }
  if (config.token.empty() && !isLoopback(config.bind)) {
    throw ConfigError("bind: " + config.bind +
                      " is reachable from other hosts; set a token (--token, --token-file or "
                      "TOWERSCAN_TOKEN) or bind 127.0.0.1");
  }
  return config;
}

}  // namespace towerscan::server
