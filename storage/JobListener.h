#pragma once
/// Idle workers wait for queued jobs on PostgreSQL's LISTEN/NOTIFY: Store::notifyJobQueued
/// and the queueing writes send on kJobsChannel, a JobListener on each node hears it.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

namespace towerscan::storage {

class PostgresDatabase;

/// The channel a job's queueing (upload, retry, re-queue at shutdown) is announced on.
inline constexpr std::string_view kJobsChannel = "towerscan_jobs";

/// One connection of its own that LISTENs on kJobsChannel. Not thread-safe.
class JobListener {
 public:
  /// Connects and listens; throws DbError when the server cannot be reached.
  explicit JobListener(const std::string& url);
  ~JobListener();
  JobListener(const JobListener&) = delete;
  JobListener& operator=(const JobListener&) = delete;

  /// Waits up to `timeout` for a notification; true when one (or more) arrived. Throws
  /// DbError when the connection is lost (reconnect with a new listener).
  bool wait(std::chrono::milliseconds timeout);

 private:
  std::unique_ptr<PostgresDatabase> db_;
};

}  // namespace towerscan::storage
