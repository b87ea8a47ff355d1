#pragma once
/// Resumable (tus) uploads on disk: data-dir/resumable/<id>.part holds the bytes received,
/// <id>.info the record (length, committed offset, metadata, outcome), replaced atomically
/// (write, fsync, rename, fsync the folder). Only bytes fsynced before the record names them
/// count, so a crash or a restart keeps every committed byte and nothing torn. Not in
/// uploads/, whose leftovers are removed at start.

#include "storage/Sha256.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::storage {

class DataDir;

/// One upload's record, as its .info file holds it.
struct ResumableInfo {
  std::string id;  ///< 32 hex digits, random
  std::uint64_t length = 0;
  std::uint64_t offset = 0;  ///< bytes fsynced and committed
  std::int64_t created_s = 0;
  std::int64_t expires_s = 0;
  std::string metadata;         ///< the Upload-Metadata header as sent
  std::string idempotency_key;  ///< the client's, or "tus:<id>" (so a finish is found again)
  bool client_key = false;      ///< idempotency_key is the client's Idempotency-Key
  /// Once stored as a scan: its ids, and whether the key replayed an earlier scan.
  std::int64_t scan_id = 0;
  std::int64_t job_id = 0;
  bool replayed = false;
  /// Once refused as a scan (the file was not a readable scan): the answer's status and detail.
  int refused_status = 0;
  std::string refused_detail;

  [[nodiscard]] bool finished() const { return scan_id != 0 || refused_status != 0; }
};

/// The digest a client's Upload-Checksum gives for one chunk: sha1 or sha256 of its bytes.
class ChunkDigest {
 public:
  /// "sha1" or "sha256"; throws std::invalid_argument for another name.
  explicit ChunkDigest(const std::string& algorithm);
  ~ChunkDigest();
  ChunkDigest(const ChunkDigest&) = delete;
  ChunkDigest& operator=(const ChunkDigest&) = delete;
  void update(const char* data, std::size_t size);
  /// The raw digest bytes; the digest cannot be updated afterwards.
  [[nodiscard]] std::string finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

class ResumableUploads {
 public:
  /// Loads the records in data-dir/resumable (made if missing); removes a .part without a
  /// record and records whose file is gone before they finished.
  ResumableUploads(const DataDir& data, std::int64_t expiry_s);
  ~ResumableUploads();
  ResumableUploads(const ResumableUploads&) = delete;
  ResumableUploads& operator=(const ResumableUploads&) = delete;

  /// A new empty upload of `length` bytes (its empty .part and its record written).
  ResumableInfo create(std::uint64_t length, std::string metadata,
                       std::optional<std::string> idempotency_key);
  [[nodiscard]] std::optional<ResumableInfo> find(const std::string& id) const;
  /// The live upload created under the client's Idempotency-Key `key`.
  [[nodiscard]] std::optional<ResumableInfo> findByKey(const std::string& key) const;
  /// The bytes unfinished uploads will still need (their lengths less what they hold).
  [[nodiscard]] std::uint64_t reservedBytes() const;
  /// Removes the upload's files and record; false when it does not exist or is held.
  bool remove(const std::string& id);
  /// Removes every upload past its expiry that is not held; returns how many.
  int sweep();
  [[nodiscard]] std::int64_t expirySeconds() const { return expiry_s_; }
  [[nodiscard]] std::filesystem::path partPath(const std::string& id) const;

  /// The one writer of an upload at a time (a PATCH, or its completion).
  class Lease {
   public:
    ~Lease();
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Lease(Lease&& other) noexcept;
    Lease& operator=(Lease&&) = delete;

    [[nodiscard]] const ResumableInfo& info() const { return info_; }
    /// Opens the .part for appending at the committed offset (a longer file, bytes never
    /// committed, is cut back first).
    void open();
    /// Appends bytes after the committed ones (through a 1 MiB buffer); throws FileError.
    void write(const char* data, std::size_t size);
    /// Bytes written since the last commit.
    [[nodiscard]] std::uint64_t pending() const { return written_ - info_.offset; }
    /// Flushes and fsyncs the written bytes, then records them as committed.
    void commit();
    /// Drops the bytes written since the last commit (a chunk whose checksum failed).
    void discard();
    /// The SHA-256 of the whole committed file (offset == length).
    [[nodiscard]] std::string sha256();
    /// Records the scan the finished file became (its .part has been moved to scans/).
    void stored(std::int64_t scan_id, std::int64_t job_id, bool replayed);
    /// Records that the finished file was refused, and removes what is left of it.
    void refused(int status, const std::string& detail);

   private:
    friend class ResumableUploads;
    Lease(ResumableUploads& owner, ResumableInfo info);
    void flush();
    void save();

    ResumableUploads* owner_;
    ResumableInfo info_;
    int fd_ = -1;
    std::uint64_t written_ = 0;
    std::string buffer_;
  };

  /// The lease of upload `id`; nullopt when another request holds it. Throws
  /// std::out_of_range when there is no such upload.
  [[nodiscard]] std::optional<Lease> acquire(const std::string& id);

 private:
  struct Entry {
    ResumableInfo info;
    bool held = false;
    /// The SHA-256 of the first `hashed` bytes of the .part: kept while the process runs
    /// (read again from the file after a restart).
    std::shared_ptr<Sha256> hash;
    std::uint64_t hashed = 0;
  };

  void saveInfo(const ResumableInfo& info) const;
  void removeFiles(const std::string& id) const;
  [[nodiscard]] std::filesystem::path infoPath(const std::string& id) const;

  std::filesystem::path dir_;
  std::int64_t expiry_s_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> uploads_;
};

/// Seconds since the epoch, as records hold times.
[[nodiscard]] std::int64_t unixSeconds();

}  // namespace towerscan::storage
