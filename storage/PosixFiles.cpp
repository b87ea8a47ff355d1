#include "storage/PosixFiles.h"

#include "storage/FileStore.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>

namespace towerscan::storage {

void throwErrno(const std::string& what) {
  const int e = errno;
  throw FileError(what + ": " + std::strerror(e), e);
}

std::string randomName() {
  std::random_device device;
  std::uniform_int_distribution<std::uint64_t> pick;
  const std::uint64_t a = pick(device);
  const std::uint64_t b = pick(device);
  char text[33];
  std::snprintf(text, sizeof text, "%016llx%016llx", static_cast<unsigned long long>(a),
                static_cast<unsigned long long>(b));
  return text;
}

void fsyncDir(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throwErrno("open " + dir.string());
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throwErrno("fsync " + dir.string());
}

}  // namespace towerscan::storage
