#pragma once
/// The data dir's lock. With SQLite it is exclusive: one `towerscan serve` per data folder (a
/// second server would delete the first one's in-flight uploads and re-queue the job it is
/// running). With PostgreSQL every node (API and worker) shares the folder and takes it shared,
/// which still keeps a SQLite server out of it; a node that finds the folder unused holds it
/// exclusively until share(), so that it alone may sweep what a crash left.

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
  enum class Mode { Exclusive, Shared };
  /// Creates the folder if needed; throws DataDirInUse when another process holds the
  /// lock in a conflicting mode, std::system_error when the lock file cannot be opened.
  /// Shared waits up to 5 s for a node that holds the folder alone while it sweeps.
  explicit DataLock(const std::filesystem::path& root, Mode mode = Mode::Exclusive);
  ~DataLock();
  /// True while no other process uses the folder (always for Exclusive).
  [[nodiscard]] bool alone() const { return alone_; }
  /// Shared mode: lets the other nodes in (after the sweep); alone() turns false.
  void share();
  DataLock(const DataLock&) = delete;
  DataLock& operator=(const DataLock&) = delete;

 private:
  int fd_ = -1;
  bool shared_ = false;
  bool alone_ = false;
};

}  // namespace towerscan::storage
