#pragma once
/// Scan files on disk: uploads stream into data-dir/uploads/<random>.part and are renamed
/// to data-dir/scans/<scan_id>.<ext> when complete. No path ever comes from a client.

#include "storage/Sha256.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::storage {

/// A file-system failure; `error_number` is errno (ENOSPC for a full disk).
class FileError : public std::runtime_error {
 public:
  FileError(const std::string& message, int error_number)
      : std::runtime_error(message), errno_(error_number) {}
  [[nodiscard]] int errorNumber() const { return errno_; }
  /// ENOSPC or EDQUOT: the disk (or quota) is full.
  [[nodiscard]] bool noSpace() const;

 private:
  int errno_;
};

/// Throws the FileError of errno for `what` ("write upload: No space left on device").
[[noreturn]] void throwErrno(const std::string& what);
/// 32 random hex digits, for names no client chooses.
[[nodiscard]] std::string randomName();
/// fsyncs a folder, so that a rename or a new file in it survives a crash.
void fsyncDir(const std::filesystem::path& dir);

/// `message` with each occurrence of `path` replaced by `name`: readers' messages name the
/// file they read, and clients and job reasons see what the file is, never where it lies.
[[nodiscard]] std::string scrubPath(std::string message, const std::string& path,
                                    const std::string& name);

/// The data directory's layout. Creating it makes the folders.
class DataDir {
 public:
  explicit DataDir(std::filesystem::path root);
  [[nodiscard]] const std::filesystem::path& root() const { return root_; }
  [[nodiscard]] std::filesystem::path databasePath() const { return root_ / "towerscan.db"; }
  [[nodiscard]] std::filesystem::path scansDir() const { return root_ / "scans"; }
  [[nodiscard]] std::filesystem::path uploadsDir() const { return root_ / "uploads"; }
  /// data-dir/scans/<id>.<extension>; the extension is one of ours (e.g. "ply").
  [[nodiscard]] std::filesystem::path scanPath(std::int64_t scan_id,
                                               std::string_view extension) const;
  /// What a database row stores for that file: "scans/<id>.<extension>", relative to the
  /// data dir, so that the same folder reached by another path (absolute, a symlink, a
  /// restored copy) still finds its files.
  [[nodiscard]] static std::string storedScanPath(std::int64_t scan_id, std::string_view extension);
  /// The file a row's stored path names: its file name in scans/ (rows written before paths
  /// were relative hold the data dir as it was then written, which may no longer lead there).
  [[nodiscard]] std::filesystem::path resolve(const std::string& stored) const;
  /// At start: uploads that never completed (a crash mid-upload). Returns how many.
  int removePartialUploads() const;
  /// At start: scan files whose scan id has no database row (a crash between rename and
  /// commit). Only files named <id>.… are candidates: a file whose id has a row, or any
  /// other file, is never deleted.
  int removeOrphanScans(const std::vector<std::int64_t>& known_scan_ids) const;
  /// Bytes free for an unprivileged writer on the data dir's file system.
  [[nodiscard]] std::uintmax_t freeBytes() const;

 private:
  std::filesystem::path root_;
};

/// One upload being streamed to a temporary file, hashed on the way. The file (wherever
/// it was moved) is removed on destruction unless keep() was called. Not thread-safe.
class UploadFile {
 public:
  /// Creates uploads/<random>.part exclusively.
  explicit UploadFile(const DataDir& dir);
  /// Takes over a file received and fsynced elsewhere (a finished resumable upload), with
  /// its size and SHA-256, as if it had been streamed here and finished.
  UploadFile(std::filesystem::path finished, std::uint64_t size, std::string sha256);
  ~UploadFile();
  UploadFile(const UploadFile&) = delete;
  UploadFile& operator=(const UploadFile&) = delete;

  /// Appends bytes; throws FileError (noSpace() for a full disk).
  void write(const char* data, std::size_t size);
  /// Flushes, fsyncs and closes; the hash and size are then final. Nothing to do once finished.
  void finish();
  /// Renames the finished file to `destination` and fsyncs its folder.
  void moveTo(const std::filesystem::path& destination);
  /// The database row now refers to the file: leave it on destruction.
  void keep() { kept_ = true; }

  [[nodiscard]] std::uint64_t size() const { return size_; }
  [[nodiscard]] const std::string& sha256() const { return digest_; }
  /// The first bytes (up to 64 KiB), for sniffing the format.
  [[nodiscard]] const std::string& head() const { return head_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  void flush();

  std::filesystem::path path_;
  int fd_ = -1;
  bool kept_ = false;
  std::uint64_t size_ = 0;
  std::string buffer_;
  std::string head_;
  Sha256 hasher_;
  std::string digest_;
};

}  // namespace towerscan::storage
