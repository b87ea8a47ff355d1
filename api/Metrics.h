#pragma once
/// The service's counters and histograms, rendered in the Prometheus text exposition format
/// (version 0.0.4) for GET /metrics.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::api {

/// The Content-Type of the exposition format.
inline constexpr std::string_view kMetricsContentType = "text/plain; version=0.0.4; charset=utf-8";

/// The index into routes() of the route that serves `method` `path`, or none. The same verdicts
/// as routePattern()'s expressions, without a regex or an allocation (it runs on every request).
[[nodiscard]] std::optional<std::size_t> matchRoute(std::string_view method, std::string_view path);

/// A histogram with fixed upper bounds. Thread-safe and lock-free.
class Histogram {
 public:
  explicit Histogram(std::span<const double> upper_bounds);
  void observe(double value);
  [[nodiscard]] std::uint64_t count() const;
  /// Appends the _bucket, _sum and _count lines of `name` with `labels` ("a=\"b\"" or "").
  void render(std::string& out, std::string_view name, std::string_view labels) const;

 private:
  std::span<const double> bounds_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> counts_;  ///< per bucket, not cumulative; +Inf last
  std::atomic<double> sum_{0.0};
};

/// Values read from the store when /metrics is scraped.
struct ScrapeValues {
  /// Jobs per state, in storage::JobState order (queued, running, succeeded, failed, cancelled).
  std::array<std::int64_t, 5> jobs{};
  /// Uploads being received now.
  int active_uploads = 0;
};

/// Thread-safe. Request counting is lock-free (atomic slots preallocated per route, method and
/// status); stage observations take a short mutex (a handful per job).
class Metrics {
 public:
  Metrics();

  /// One answered request. `method` and `path` as received: counted under the route template
  /// that serves them, or route "other".
  void countRequest(std::string_view method, std::string_view path, int status, double seconds);
  /// Bytes of upload bodies received (refused uploads too).
  void countUploadBytes(std::uint64_t bytes);
  /// One finished pipeline stage of a job ("read", "preprocess", "faces", "contours.upper", ...).
  void observeStage(std::string_view stage, double seconds);

  /// The whole exposition text.
  [[nodiscard]] std::string render(const ScrapeValues& values) const;

 private:
  /// Label sets a request can be counted under: each route, then each method on no route.
  [[nodiscard]] std::size_t slotOf(std::string_view method, std::string_view path) const;
  [[nodiscard]] std::string slotLabels(std::size_t slot) const;

  double start_time_s_;
  std::size_t slots_;
  /// [slot][status - 100]; 0 holds statuses outside 100–599.
  std::unique_ptr<std::atomic<std::uint64_t>[]> requests_;
  std::vector<std::unique_ptr<Histogram>> durations_;  ///< per slot
  std::atomic<std::uint64_t> upload_bytes_{0};
  mutable std::mutex stages_mutex_;
  std::map<std::string, Histogram, std::less<>> stages_;
};

}  // namespace towerscan::api
