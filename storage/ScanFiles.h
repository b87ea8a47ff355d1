#pragma once
/// An upload on its way into a FileStore (hashed, its head kept for sniffing), and the data
/// directory's layout.

#include "storage/FileStore.h"
#include "storage/Sha256.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace towerscan::storage {

/// `message` with each occurrence of `path` replaced by `name`: readers' messages name the
/// file they read, and clients and job reasons see what the file is, never where it lies.
[[nodiscard]] std::string scrubPath(std::string message, const std::string& path,
                                    const std::string& name);

/// The data directory: the SQLite file (without --database) and, for the shared-directory
/// file store, scans/ and uploads/ (SharedDirStore). Creating it makes the folder.
class DataDir {
 public:
  explicit DataDir(std::filesystem::path root);
  [[nodiscard]] const std::filesystem::path& root() const { return root_; }
  [[nodiscard]] std::filesystem::path databasePath() const { return root_ / "towerscan.db"; }

 private:
  std::filesystem::path root_;
};

/// One upload being streamed into a file store's staged file, hashed on the way. The file
/// (wherever it was placed) is removed on destruction unless keep() was called. Not
/// thread-safe.
class UploadFile {
 public:
  explicit UploadFile(const FileStore& store);
  /// Takes over a file received and made durable elsewhere (a finished resumable upload,
  /// FileStore::adopt), with its size and SHA-256, as if it had been streamed and finished.
  UploadFile(std::unique_ptr<StagedFile> finished, std::uint64_t size, std::string sha256);

  /// Appends bytes; throws FileError (noSpace() for a full disk).
  void write(const char* data, std::size_t size);
  /// Flushes, makes durable and closes; the hash and size are then final. Nothing to do once
  /// finished.
  void finish();
  /// Stores the finished file under `key` (see scanKey).
  void place(const std::string& key) { staged_->place(key); }
  /// The database row now refers to the file: leave it on destruction.
  void keep() { staged_->keep(); }
  /// Moves the bytes back to a local file (see StagedFile::moveTo).
  void moveTo(const std::filesystem::path& local) { staged_->moveTo(local); }

  [[nodiscard]] std::uint64_t size() const { return size_; }
  [[nodiscard]] const std::string& sha256() const { return digest_; }
  /// The first bytes (up to 64 KiB), for sniffing the format.
  [[nodiscard]] const std::string& head() const { return head_; }
  /// Where the bytes can be read on this machine.
  [[nodiscard]] const std::filesystem::path& path() const { return staged_->localPath(); }

 private:
  std::unique_ptr<StagedFile> staged_;
  std::uint64_t size_ = 0;
  std::string head_;
  Sha256 hasher_;
  std::string digest_;
};

}  // namespace towerscan::storage
