#include "engine/io/OutputFile.h"

#include "engine/core/Error.h"

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>

namespace towerscan::engine::io_detail {

OutputFile::OutputFile(const std::filesystem::path& path, std::string stage)
    : path_(path), stage_(std::move(stage)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw Error(stage_, path_.string() + ": cannot create file: " + std::strerror(errno),
                ErrorKind::InvalidInput);
  }
  buffer_.reserve(kFlushBytes);
}

OutputFile::~OutputFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void OutputFile::writeNumber(double value) {
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  write({text.data(), static_cast<std::size_t>(result.ptr - text.data())});
}

void OutputFile::writeNumber(float value) {
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  write({text.data(), static_cast<std::size_t>(result.ptr - text.data())});
}

void OutputFile::writeFixed(double value, int decimals) {
  std::array<char, 64> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value,
                                    std::chars_format::fixed, decimals);
  if (result.ec != std::errc{}) {
    writeNumber(value);
    return;
  }
  write({text.data(), static_cast<std::size_t>(result.ptr - text.data())});
}

void OutputFile::flush() {
  if (buffer_.empty()) return;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    throw Error(stage_, path_.string() + ": write failed: " + std::strerror(errno),
                ErrorKind::Internal);
  }
  buffer_.clear();
}

void OutputFile::close() {
  flush();
  const int result = std::fclose(file_);
  file_ = nullptr;
  if (result != 0) {
    throw Error(stage_, path_.string() + ": write failed: " + std::strerror(errno),
                ErrorKind::Internal);
  }
}

}  // namespace towerscan::engine::io_detail
