#pragma once
/// A read-only memory-mapped file for the scan readers (internal to engine/io).

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace towerscan::engine::io_detail {

/// Maps a whole file read-only. Readers walk it front to back and call releaseBefore()
/// as they go, so the mapped pages do not add the file's size to the peak memory.
/// Not thread-safe.
class MappedFile {
 public:
  /// Throws Error(stage, ...) naming the file when it is missing or cannot be mapped.
  MappedFile(const std::filesystem::path& path, const std::string& stage);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  [[nodiscard]] const char* data() const { return data_; }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::string_view view() const { return {data_, size_}; }
  /// Drops the resident pages wholly before byte `offset` (they can still be read again).
  void releaseBefore(std::size_t offset);
  /// Drops every resident page, to start another pass from the front.
  void releaseAll();
  /// Number of '\n' in [from, size), plus one for a last line without one, releasing pages
  /// as it goes: an upper bound on the records of a text file.
  [[nodiscard]] std::size_t countLines(std::size_t from = 0);

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t released_ = 0;
};

}  // namespace towerscan::engine::io_detail
