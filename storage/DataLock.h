#pragma once
/// The data dir's exclusive lock: one `towerscan serve` per data folder. A second server
/// would delete the first one's in-flight uploads and re-queue the job it is running.

#include <filesystem>
#include <stdexcept>

namespace towerscan::storage {

/// Another process holds the lock; the message names the folder and the holder's pid.
class DataDirInUse : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// flock(LOCK_EX) on data-dir/towerscan.lock, held for the object's life (and released by
/// the kernel when the process dies, so a crash leaves no stale lock). The file holds the
/// holder's pid, for the refusal message. Take it before touching anything in the folder.
class DataLock {
 public:
  /// Creates the folder if needed; throws DataDirInUse when another process holds the
  /// lock, std::system_error when the lock file cannot be opened.
  explicit DataLock(const std::filesystem::path& root);
  ~DataLock();
  DataLock(const DataLock&) = delete;
  DataLock& operator=(const DataLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace towerscan::storage
