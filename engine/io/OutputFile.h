#pragma once
/// Buffered binary output for the scan writers (internal to engine/io).

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace towerscan::engine::io_detail {

/// Writes through a large buffer; every failure throws Error(stage, ...) naming the file.
/// Not thread-safe.
class OutputFile {
 public:
  OutputFile(const std::filesystem::path& path, std::string stage);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(std::string_view bytes) {
    if (buffer_.size() + bytes.size() > kFlushBytes) flush();
    buffer_.append(bytes);
  }
  /// Appends `value` in the shortest form that reads back exactly.
  void writeNumber(double value);
  void writeNumber(float value);
  /// Appends `value` with `decimals` digits after the point.
  void writeFixed(double value, int decimals);
  /// Flushes and closes; throws if anything failed. Call once at the end.
  void close();

 private:
  static constexpr std::size_t kFlushBytes = std::size_t{1} << 22;
  void flush();

  std::filesystem::path path_;
  std::string stage_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
};

}  // namespace towerscan::engine::io_detail
