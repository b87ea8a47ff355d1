#include "storage/ScanFiles.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <random>
#include <set>

namespace towerscan::storage {
namespace {

constexpr std::size_t kHeadBytes = 64 * 1024;
constexpr std::size_t kBufferBytes = 1 << 20;

}  // namespace

[[noreturn]] void throwErrno(const std::string& what) {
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

std::string scrubPath(std::string message, const std::string& path, const std::string& name) {
  for (std::size_t at = message.find(path); at != std::string::npos; at = message.find(path, at)) {
    message.replace(at, path.size(), name);
    at += name.size();
  }
  return message;
}

bool FileError::noSpace() const {
  return errno_ == ENOSPC || errno_ == EDQUOT;
}

DataDir::DataDir(std::filesystem::path root) : root_(std::move(root)) {
  std::filesystem::create_directories(scansDir());
  std::filesystem::create_directories(uploadsDir());
}

std::filesystem::path DataDir::scanPath(std::int64_t scan_id, std::string_view extension) const {
  return scansDir() / (std::to_string(scan_id) + "." + std::string(extension));
}

std::string DataDir::storedScanPath(std::int64_t scan_id, std::string_view extension) {
  return "scans/" + std::to_string(scan_id) + "." + std::string(extension);
}

std::filesystem::path DataDir::resolve(const std::string& stored) const {
  return scansDir() / std::filesystem::path(stored).filename();
}

int DataDir::removePartialUploads() const {
  int removed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(uploadsDir())) {
    if (entry.path().extension() == ".part") {
      std::error_code ignored;
      if (std::filesystem::remove(entry.path(), ignored)) ++removed;
    }
  }
  return removed;
}

int DataDir::removeOrphanScans(const std::vector<std::int64_t>& known_scan_ids) const {
  const std::set<std::int64_t> known(known_scan_ids.begin(), known_scan_ids.end());
  int removed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(scansDir())) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    std::int64_t id = 0;
    const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), id);
    if (ec != std::errc{} || end == name.data() || *end != '.' || known.count(id)) continue;
    std::error_code ignored;
    if (std::filesystem::remove(entry.path(), ignored)) ++removed;
  }
  return removed;
}

std::uintmax_t DataDir::freeBytes() const {
  return std::filesystem::space(root_).available;
}

UploadFile::UploadFile(const DataDir& dir) {
  for (int attempt = 0; attempt < 8 && fd_ < 0; ++attempt) {
    path_ = dir.uploadsDir() / (randomName() + ".part");
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
    if (fd_ < 0 && errno != EEXIST) throwErrno("create upload file");
  }
  if (fd_ < 0) throw FileError("cannot create a unique upload file", EEXIST);
  buffer_.reserve(kBufferBytes);
}

UploadFile::UploadFile(std::filesystem::path finished, std::uint64_t size, std::string sha256)
    : path_(std::move(finished)), size_(size), digest_(std::move(sha256)) {}

UploadFile::~UploadFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!kept_) {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
}

void UploadFile::write(const char* data, std::size_t size) {
  if (head_.size() < kHeadBytes) head_.append(data, std::min(size, kHeadBytes - head_.size()));
  hasher_.update(data, size);
  size_ += size;
  buffer_.append(data, size);
  if (buffer_.size() >= kBufferBytes) flush();
}

void UploadFile::flush() {
  const char* p = buffer_.data();
  std::size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throwErrno("write upload");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void UploadFile::finish() {
  if (fd_ < 0) return;
  flush();
  if (::fsync(fd_) != 0) throwErrno("fsync upload");
  if (::close(fd_) != 0) {
    fd_ = -1;
    throwErrno("close upload");
  }
  fd_ = -1;
  digest_ = hasher_.hexDigest();
}

void UploadFile::moveTo(const std::filesystem::path& destination) {
  if (::rename(path_.c_str(), destination.c_str()) != 0) throwErrno("rename upload");
  path_ = destination;
  fsyncDir(destination.parent_path());
}

}  // namespace towerscan::storage
