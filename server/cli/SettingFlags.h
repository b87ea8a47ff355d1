#pragma once
/// Flags that set `serve`'s and `worker`'s settings (server/workers/Config.h): `--data-dir`
/// sets data_dir. Only the flags given on the command line become Settings, so that the
/// environment and the config file fill in the rest.

#include "server/workers/Config.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <thread>

namespace towerscan::server {

class SettingFlags {
 public:
  explicit SettingFlags(CLI::App* command) : command_(command) {}

  /// `flag` ("--data-dir" or "--database-url,--database") sets `key`.
  void add(const std::string& flag, const std::string& key, const std::string& help) {
    command_->add_option(flag, values_[key], help);
  }

  /// The flags of how jobs run and are checked, the same on `serve` and `worker`, so that
  /// every node of a deployment can be given the same values.
  void addJobFlags() {
    add("--job-heartbeat-timeout-s", "job_heartbeat_timeout_s",
        "kill and fail a job whose analysis process is silent this long (default 60)");
    add("--check-tolerance-mm", "check_tolerance_mm",
        "tolerance of the automatic checks of a tower without its own (PUT "
        "/api/v1/towers/{tower}), mm (default 10)");
    add("--analysis-params", "analysis_params",
        "analysis parameters of every job and check, NAME=VALUE separated by spaces or ';' (the "
        "names of `towerscan analyze --param`; echoed in each report's method)");
    add("--seed", "seed", "seed of the analyses' random stages (default 1)");
    add("--log-format", "log_format", "text or json (default text)");
    add("--job-lease-s", "job_lease_s",
        "lease of a running job, renewed every third of it; a job whose worker died is taken "
        "over after it lapses (default 30)");
    add("--job-attempts", "job_attempts",
        "attempts of a job whose worker died before it fails (default 3)");
  }

  /// After parsing: the settings whose flags were given.
  [[nodiscard]] Settings given() const {
    Settings settings;
    for (const auto& [key, value] : values_) {
      std::string flag = "--" + key;
      std::replace(flag.begin(), flag.end(), '_', '-');
      if (command_->get_option(flag)->count() > 0) settings[key] = value;
    }
    return settings;
  }

 private:
  CLI::App* command_;
  std::map<std::string, std::string> values_;
};

/// The settings given as flags over the environment over `config_file` (none when empty), on
/// this machine's cores. Throws ConfigError.
[[nodiscard]] inline ServeConfig resolveSettings(const Settings& flags,
                                                 const std::string& config_file) {
  const Settings file = config_file.empty() ? Settings{} : readConfigFile(config_file);
  return resolveConfig(file, environmentSettings(), flags, std::thread::hardware_concurrency());
}

}  // namespace towerscan::server
