#include "storage/ScanFiles.h"

#include <algorithm>

namespace towerscan::storage {
namespace {

constexpr std::size_t kHeadBytes = 64 * 1024;

}  // namespace

std::string scrubPath(std::string message, const std::string& path, const std::string& name) {
  for (std::size_t at = message.find(path); at != std::string::npos; at = message.find(path, at)) {
    message.replace(at, path.size(), name);
    at += name.size();
  }
  return message;
}

DataDir::DataDir(std::filesystem::path root) : root_(std::move(root)) {
  std::filesystem::create_directories(root_);
}

UploadFile::UploadFile(const FileStore& store) : staged_(store.stage()) {}

UploadFile::UploadFile(std::unique_ptr<StagedFile> finished, std::uint64_t size, std::string sha256)
    : staged_(std::move(finished)), size_(size), digest_(std::move(sha256)) {}

void UploadFile::write(const char* data, std::size_t size) {
  if (head_.size() < kHeadBytes) head_.append(data, std::min(size, kHeadBytes - head_.size()));
  hasher_.update(data, size);
  size_ += size;
  staged_->write(data, size);
}

void UploadFile::finish() {
  if (!digest_.empty()) return;
  staged_->finish();
  digest_ = hasher_.hexDigest();
}

}  // namespace towerscan::storage
