#include "storage/DataLock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>

namespace towerscan::storage {

DataLock::DataLock(const std::filesystem::path& root) {
  std::filesystem::create_directories(root);
  const std::filesystem::path file = root / "towerscan.lock";
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0640);
  if (fd_ < 0) {
    throw std::system_error(errno, std::generic_category(), "cannot open " + file.string());
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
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
    throw DataDirInUse("the data folder " + root.string() +
                       " is in use by another towerscan server (pid " +
                       (holder.empty() ? std::string("unknown") : holder) +
                       "); stop it first, or give this one another --data-dir");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  // Without the pid the lock still holds; a refused second server then says "pid unknown".
  if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, pid.data(), pid.size(), 0);
}

DataLock::~DataLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace towerscan::storage
