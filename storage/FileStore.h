#pragma once
/// Scan files behind one interface, so that service/ and api/ never know where they lie. A
/// key names a stored file: "scans/<scan id>.<extension>", what a database row holds. The
/// shared directory (SharedDirStore.h) is the first backend; an S3-compatible one would be
/// another FileStore, chosen where server/ builds it, with service/ and api/ unchanged.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::storage {

/// A storage failure; `error_number` is errno (ENOSPC for a full disk).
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

/// The bytes of one new file on their way in: a local file, private to this process, until
/// place() stores it under its key. Removed (wherever it was placed) on destruction unless
/// keep() was called. Not thread-safe.
class StagedFile {
 public:
  virtual ~StagedFile() = default;
  /// Appends bytes; throws FileError (noSpace() for a full disk).
  virtual void write(const char* data, std::size_t size) = 0;
  /// Durable and closed: nothing more is written.
  virtual void finish() = 0;
  /// Stores the finished bytes under `key`, durably, before it returns.
  virtual void place(const std::string& key) = 0;
  /// A database row now refers to the file: leave it on destruction.
  virtual void keep() = 0;
  /// Moves the bytes to a local file and keeps them there (a resumable upload whose
  /// completion failed for a fault, not the file's, goes back to its part file).
  virtual void moveTo(const std::filesystem::path& local) = 0;
  /// Where the bytes can be read on this machine (the format sniffer reads them there).
  [[nodiscard]] virtual const std::filesystem::path& localPath() const = 0;
};

/// A stored file as a local file the engine's readers open or map; it stays readable while
/// this lives (a remote backend's local copy would go with it).
class ReadableFile {
 public:
  virtual ~ReadableFile() = default;
  [[nodiscard]] virtual const std::filesystem::path& path() const = 0;
};

/// Thread-safe; every node of a deployment may use the same store at once.
class FileStore {
 public:
  virtual ~FileStore() = default;
  /// A new staged file, named uniquely across nodes and processes.
  [[nodiscard]] virtual std::unique_ptr<StagedFile> stage() const = 0;
  /// A local file written and made durable elsewhere (a finished resumable upload), as a
  /// staged file that is finished; removed on destruction unless placed and kept.
  [[nodiscard]] virtual std::unique_ptr<StagedFile> adopt(std::filesystem::path finished) const = 0;
  /// The file under `key`, for reading (a missing file fails when the reader opens it).
  [[nodiscard]] virtual std::unique_ptr<ReadableFile> open(const std::string& key) const = 0;
  /// Removes the file under `key`; false when there was none. Throws FileError.
  virtual bool remove(const std::string& key) const = 0;
  /// The key of every stored file (the orphan sweep's candidates).
  [[nodiscard]] virtual std::vector<std::string> keys() const = 0;
  /// At start: staged files this node's earlier processes left (a crash mid-upload), never
  /// another live process's. Returns how many were removed.
  virtual int removeAbandonedStaging() const = 0;
  /// Bytes new files may still take (the upload limit and readiness).
  [[nodiscard]] virtual std::uintmax_t freeBytes() const = 0;
};

/// The key of a scan's file: "scans/<id>.<extension>"; the extension is one of ours ("ply",
/// "s2.ply").
[[nodiscard]] std::string scanKey(std::int64_t scan_id, std::string_view extension);
/// The scan id a key names ("scans/7.s2.ply" gives 7); nullopt for any other key.
[[nodiscard]] std::optional<std::int64_t> scanIdOfKey(const std::string& key);
/// Removes the files whose key names a scan id not in `known_scan_ids` (a crash between
/// placing a file and committing its row). A file whose id has a row, or whose key names no
/// scan, is never deleted. Returns how many were removed.
int removeOrphanScans(const FileStore& store, const std::vector<std::int64_t>& known_scan_ids);

}  // namespace towerscan::storage
