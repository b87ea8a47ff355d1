#pragma once
/// `towerscan serve` settings from flags, the environment and a config file: flags win over
/// the environment (TOWERSCAN_<KEY>), the environment over the file.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace towerscan::server {

/// key → raw value, keys in snake_case ("data_dir").
using Settings = std::map<std::string, std::string>;

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ServeConfig {
  int port = 8080;
  /// Listening address; anything but loopback needs a token.
  std::string bind = "127.0.0.1";
  std::filesystem::path data_dir = "./var";
  /// A PostgreSQL URL (postgresql://…) for the records; empty: SQLite in data_dir.
  std::string database_url;
  /// Jobs run at once; default one per two cores; 0 (serve): an API node only.
  int workers = 1;
  /// Threads each job's engine loops may use; default cores / workers.
  int threads_per_job = 1;
  /// Bearer token; empty means none (loopback only). From token, else token_file.
  std::string token;
  std::uint64_t max_upload_bytes = std::uint64_t{8} << 30;
  int max_concurrent_uploads = 4;
  /// Uploads are refused and /readyz fails below this much free disk, bytes.
  std::uint64_t min_free_bytes = std::uint64_t{1} << 30;
  /// Uploads slower than this on average after 30 s are cut off (408), bytes/s.
  std::uint64_t min_upload_bytes_per_s = 16 * 1024;
  /// Seconds an upload may run before min_upload_bytes_per_s applies.
  int upload_rate_grace_s = 30;
  /// Seconds a resumable upload is kept (unfinished, or its record once a scan) (24 h).
  std::int64_t upload_expiry_s = 24 * 3600;
  /// Bytes all unfinished resumable uploads may announce together (64 GiB).
  std::uint64_t max_resumable_bytes = std::uint64_t{64} << 30;
  /// HTTP connection threads (each keep-alive client holds one).
  int http_threads = 64;
  /// More threads started when all http_threads are busy (slow or idle clients), ended
  /// after 5 s idle; so a few drip-feeding clients cannot take every thread.
  int http_spare_threads = 256;
  /// Socket read and write timeouts, seconds (a stalled upload ends after this).
  int timeout_s = 30;
  /// "text" or "json".
  std::string log_format = "text";
  /// A job whose analysis process sends no heartbeat (one a second) for this long is
  /// killed and failed with that reason, seconds.
  int job_heartbeat_timeout_s = 60;
  /// A running job's lease, renewed every third of it; a worker that stops renewing (killed,
  /// cut off) loses the job to another within about this long, seconds.
  int job_lease_s = 30;
  /// Attempts of a job whose lease lapsed; then it fails with the reason.
  int job_attempts = 3;
  /// Tolerance of the automatic checks of a tower that has none of its own, mm.
  double check_tolerance_mm = 10.0;
  /// The analysis parameters every job and check runs with, as NAME=VALUE assignments
  /// (the names of `towerscan analyze --param`); empty keeps the defaults.
  std::vector<std::string> analysis_params;
  /// Seed of the random stages of every job.
  std::uint64_t seed = 1;
  /// Erection tolerances of a tower that has none of its own: verticality H/n (n), or a fixed
  /// bound in mm when set; the corner step, mm; the contact ratio; the thickest shim, mm.
  double erection_verticality_ratio = 4000.0;
  std::optional<double> erection_verticality_mm;
  double erection_corner_step_mm = 3.0;
  double erection_min_contact_ratio = 0.5;
  double erection_max_shim_mm = 6.0;
  /// Webhooks: the callback hosts ("host", "host:port") or URL prefixes the server may POST
  /// to (empty: webhooks off); the signature's secret; the retry bounds and schedule.
  std::vector<std::string> webhook_allow;
  std::string webhook_secret;
  int webhook_max_attempts = 12;
  double webhook_max_age_s = 86400.0;
  double webhook_backoff_s = 10.0;
  double webhook_max_backoff_s = 3600.0;
  int webhook_timeout_s = 10;
};

/// The keys a config file or TOWERSCAN_* variable may set.
[[nodiscard]] const std::map<std::string, std::string>& settingDescriptions();

/// Reads `key = value` lines (# comments, '-' or '_' in keys) or, when the file starts
/// with '{', one JSON object. Throws ConfigError naming the file and line.
[[nodiscard]] Settings readConfigFile(const std::filesystem::path& path);

/// TOWERSCAN_PORT, TOWERSCAN_DATA_DIR, … from the process environment.
[[nodiscard]] Settings environmentSettings();

/// Layers the three sources (flags over environment over file) on the defaults and
/// validates. Throws ConfigError with the key and the reason.
[[nodiscard]] ServeConfig resolveConfig(const Settings& file, const Settings& environment,
                                        const Settings& flags, unsigned cores);

/// True for 127.0.0.0/8, ::1 and localhost.
[[nodiscard]] bool isLoopback(const std::string& address);

}  // namespace towerscan::server
