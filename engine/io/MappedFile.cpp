#include "engine/io/MappedFile.h"

#include "engine/core/Error.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace towerscan::engine::io_detail {
namespace {

// Release in large steps: madvise per page would cost more than it saves.
constexpr std::size_t kReleaseStep = std::size_t{8} << 20;

}  // namespace

MappedFile::MappedFile(const std::filesystem::path& path, const std::string& stage) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    throw Error(stage, path.string() + ": cannot open: " + std::strerror(error),
                error == ENOENT ? ErrorKind::NotFound : ErrorKind::InvalidInput);
  }
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    throw Error(stage, path.string() + ": not a regular file");
  }
  size_ = static_cast<std::size_t>(info.st_size);
  if (size_ > 0) {
    void* mapped = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (mapped == MAP_FAILED) {
      const int error = errno;
      ::close(fd);
      throw Error(stage, path.string() + ": cannot map: " + std::strerror(error),
                  ErrorKind::Internal);
    }
    data_ = static_cast<const char*>(mapped);
    ::madvise(mapped, size_, MADV_SEQUENTIAL);
    ::madvise(mapped, size_, MADV_WILLNEED);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(const_cast<char*>(data_), size_);
}

void MappedFile::releaseBefore(std::size_t offset) {
  if (data_ == nullptr || offset < released_ + kReleaseStep) return;
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  const std::size_t end = offset / page * page;
  if (end <= released_) return;
  ::madvise(const_cast<char*>(data_) + released_, end - released_, MADV_DONTNEED);
  released_ = end;
}

void MappedFile::releaseAll() {
  if (data_ != nullptr) ::madvise(const_cast<char*>(data_), size_, MADV_DONTNEED);
  released_ = 0;
}

std::size_t MappedFile::countLines(std::size_t from) {
  std::size_t lines = 0;
  for (std::size_t pos = from; pos < size_; pos += kReleaseStep) {
    const char* begin = data_ + pos;
    lines += static_cast<std::size_t>(
        std::count(begin, begin + std::min(kReleaseStep, size_ - pos), '\n'));
    releaseBefore(pos);
  }
  if (size_ > from && data_[size_ - 1] != '\n') ++lines;
  releaseAll();
  return lines;
}

}  // namespace towerscan::engine::io_detail
