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

void UploadFile::write(const char* data, std::size_t size) {
  if (head_.size() < kHeadBytes) head_.append(data, std::min(size, kHeadBytes - head_.size()));
  hasher_.update(data, size);
  size_ += size;
  staged_->write(data, size);
}

void UploadFile::finish() {
  staged_->finish();
  digest_ = hasher_.hexDigest();
}

}  // namespace towerscan::storage
