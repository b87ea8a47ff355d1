#include "storage/DataLock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>

namespace towerscan::storage {

DataLock::DataLock(const std::filesystem::path& root, Mode mode) {
  std::filesystem::create_directories(root);
  const std::filesystem::path file = root / "towerscan.lock";
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0640);
  if (fd_ < 0) {
    throw std::system_error(errno, std::generic_category(), "cannot open " + file.string());
  }
  const bool shared = mode == Mode::Shared;
  shared_ = shared;
  // A sharing node first tries to hold the folder alone (nobody else uses it: it may sweep);
  // else it shares, waiting out another node's sweep.
  alone_ = ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
  bool locked = alone_;
  for (int attempt = 0; shared && !locked && attempt < 50; ++attempt) {
    locked = ::flock(fd_, LOCK_SH | LOCK_NB) == 0;
    if (!locked && errno != EWOULDBLOCK) break;
    if (!locked) ::usleep(100'000);
  }
  if (!locked) {
    const int error = errno;
    char text[32] = {};
    const ssize_t n = ::pread(fd_, text, sizeof text - 1, 0);
    std::string holder = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : "";
    holder = holder.substr(0, holder.find_first_not_of("0123456789"));
    ::close(fd_);
    fd_ = -1;
    if (error != EWOULDBLOCK) {
      throw std::system_error(error, std::generic_category(), "cannot lock " + file.string());
    }
    const std::string pid = holder.empty() ? std::string("unknown") : holder;
    if (shared) {
      throw DataDirInUse("the data folder " + root.string() +
                         " is in use by a towerscan server keeping its records in SQLite (pid " +
                         pid + "); nodes on PostgreSQL share a data folder only with each other");
    }
    throw DataDirInUse("the data folder " + root.string() +
                       " is in use by another towerscan server (pid " + pid +
                       "); stop it first, or give this one another --data-dir");
  }
  // Many holders share the lock: the pid is the exclusive holder's alone.
  if (shared) return;
  alone_ = true;
  const std::string pid = std::to_string(::getpid()) + "\n";
  // Without the pid the lock still holds; a refused second server then says "pid unknown".
  if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, pid.data(), pid.size(), 0);
}

void DataLock::share() {
  if (shared_ && alone_ && ::flock(fd_, LOCK_SH) == 0) alone_ = false;
}

DataLock::~DataLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace towerscan::storage
