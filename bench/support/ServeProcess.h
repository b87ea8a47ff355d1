#pragma once
/// What the service benches share: a real `towerscan serve` started on a free port and its
/// resident memory (percentiles of measured times: engine/core/Statistics.h).

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace towerscan::bench {

struct ServeProcess {
  pid_t pid = -1;
  int port = 0;
};

/// Starts `binary serve --port 0 --data-dir DIR/var` followed by `extra_args`, with stdout
/// and stderr in DIR/serve.out and DIR/serve.err, and waits (up to 30 s) for the port it
/// prints. Throws std::runtime_error when it cannot start or prints no port.
[[nodiscard]] ServeProcess startServe(const std::string& binary, const std::filesystem::path& dir,
                                      const std::vector<std::string>& extra_args = {});

/// VmRSS of `pid` in KiB, -1 when it cannot be read.
[[nodiscard]] long rssKb(pid_t pid);

/// A whole file as bytes; empty when it cannot be read.
[[nodiscard]] std::string slurp(const std::filesystem::path& path);

}  // namespace towerscan::bench
