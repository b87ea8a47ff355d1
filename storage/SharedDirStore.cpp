#include "storage/SharedDirStore.h"

#include "storage/PosixFiles.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <optional>

namespace towerscan::storage {
namespace {

constexpr std::size_t kBufferBytes = 1 << 20;
constexpr std::string_view kPart = ".part";

std::string hostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0 || name[0] == '\0') return "localhost";
  std::string host(name);
  for (char& c : host) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '_';
    if (!safe) c = '_';
  }
  return host;
}

// The pid in a staged file's name written by `host` ("<host>.<pid>.<random>.part"); nullopt
// for another host's name or one from before names carried a host.
std::optional<long> stagingPid(const std::string& name, const std::string& host) {
  if (name.compare(0, host.size() + 1, host + ".") != 0) return std::nullopt;
  const char* begin = name.data() + host.size() + 1;
  long pid = 0;
  const auto [stop, ec] = std::from_chars(begin, name.data() + name.size(), pid);
  if (ec != std::errc{} || stop == begin || *stop != '.') return std::nullopt;
  return pid;
}

// Whether a name has the "<host>.<pid>.<random>.part" form at all (any host).
bool namesAHost(const std::string& name) {
  return std::count(name.begin(), name.end(), '.') >= 3;
}

class SharedDirFile final : public StagedFile {
 public:
  explicit SharedDirFile(const SharedDirStore& store) : store_(store) {
    const std::string prefix = stagingPrefix();
    for (int attempt = 0; attempt < 8 && fd_ < 0; ++attempt) {
      path_ = store.uploadsDir() / (prefix + randomName() + std::string(kPart));
      fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
      if (fd_ < 0 && errno != EEXIST) throwErrno("create upload file");
    }
    if (fd_ < 0) throw FileError("cannot create a unique upload file", EEXIST);
    buffer_.reserve(kBufferBytes);
  }
  // A finished local file taken over as it is (FileStore::adopt).
  SharedDirFile(const SharedDirStore& store, std::filesystem::path finished)
      : store_(store), path_(std::move(finished)) {}
  ~SharedDirFile() override {
    if (fd_ >= 0) ::close(fd_);
    if (!kept_) {
      std::error_code ignored;
      std::filesystem::remove(path_, ignored);
    }
  }
  SharedDirFile(const SharedDirFile&) = delete;
  SharedDirFile& operator=(const SharedDirFile&) = delete;

  void write(const char* data, std::size_t size) override {
    buffer_.append(data, size);
    if (buffer_.size() >= kBufferBytes) flush();
  }

  void finish() override {
    if (fd_ < 0) return;  // adopted: finished already
    flush();
    if (::fsync(fd_) != 0) throwErrno("fsync upload");
    if (::close(fd_) != 0) {
      fd_ = -1;
      throwErrno("close upload");
    }
    fd_ = -1;
  }

  void place(const std::string& key) override {
    const std::filesystem::path destination = store_.resolve(key);
    if (::rename(path_.c_str(), destination.c_str()) != 0) throwErrno("rename upload");
    path_ = destination;
    fsyncDir(destination.parent_path());
  }

  void keep() override { kept_ = true; }

  void moveTo(const std::filesystem::path& local) override {
    if (::rename(path_.c_str(), local.c_str()) != 0) throwErrno("rename upload");
    path_ = local;
    fsyncDir(local.parent_path());
    kept_ = true;
  }

  [[nodiscard]] const std::filesystem::path& localPath() const override { return path_; }

 private:
  void flush() {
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

  const SharedDirStore& store_;
  std::filesystem::path path_;
  int fd_ = -1;
  bool kept_ = false;
  std::string buffer_;
};

// The file itself: every node reads it in place.
class SharedDirReadable final : public ReadableFile {
 public:
  explicit SharedDirReadable(std::filesystem::path path) : path_(std::move(path)) {}
  [[nodiscard]] const std::filesystem::path& path() const override { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace

std::string stagingPrefix() {
  static const std::string host = hostName();
  return host + "." + std::to_string(::getpid()) + ".";
}

SharedDirStore::SharedDirStore(std::filesystem::path root) : root_(std::move(root)) {
  std::filesystem::create_directories(scansDir());
  std::filesystem::create_directories(uploadsDir());
}

std::unique_ptr<StagedFile> SharedDirStore::stage() const {
  return std::make_unique<SharedDirFile>(*this);
}

std::unique_ptr<StagedFile> SharedDirStore::adopt(std::filesystem::path finished) const {
  return std::make_unique<SharedDirFile>(*this, std::move(finished));
}

std::unique_ptr<ReadableFile> SharedDirStore::open(const std::string& key) const {
  return std::make_unique<SharedDirReadable>(resolve(key));
}

bool SharedDirStore::remove(const std::string& key) const {
  std::error_code error;
  const bool removed = std::filesystem::remove(resolve(key), error);
  if (error) throw FileError("remove " + key + ": " + error.message(), error.value());
  return removed;
}

std::vector<std::string> SharedDirStore::keys() const {
  std::vector<std::string> keys;
  for (const auto& entry : std::filesystem::directory_iterator(scansDir())) {
    if (entry.is_regular_file()) keys.push_back("scans/" + entry.path().filename().string());
  }
  return keys;
}

std::filesystem::path SharedDirStore::resolve(const std::string& key) const {
  return scansDir() / std::filesystem::path(key).filename();
}

int SharedDirStore::removeAbandonedStaging() const {
  const std::string prefix = stagingPrefix();
  const std::string host = prefix.substr(0, prefix.find('.'));
  int removed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(uploadsDir())) {
    if (entry.path().extension() != kPart) continue;
    const std::string name = entry.path().filename().string();
    const auto pid = stagingPid(name, host);
    if (pid) {
      const bool gone = ::kill(static_cast<pid_t>(*pid), 0) != 0 && errno == ESRCH;
      if (!gone && *pid != ::getpid()) continue;
    } else if (namesAHost(name)) {
      continue;  // another node's
    }
    std::error_code ignored;
    if (std::filesystem::remove(entry.path(), ignored)) ++removed;
  }
  return removed;
}

std::uintmax_t SharedDirStore::freeBytes() const {
  return std::filesystem::space(root_).available;
}

}  // namespace towerscan::storage
