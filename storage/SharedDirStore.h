#pragma once
/// The shared-directory backend of FileStore: data-dir/scans/ on a disk, or on a mount that
/// every node sees (NFS, CephFS, EFS). A file is staged as
/// data-dir/uploads/<host>.<pid>.<random>.part, fsynced, renamed into scans/ and the folder
/// fsynced, so a crash leaves either the whole file under its key or none. No path ever
/// comes from a client.

#include "storage/FileStore.h"

#include <filesystem>
#include <string>

namespace towerscan::storage {

class SharedDirStore final : public FileStore {
 public:
  /// Creates scans/ and uploads/ under `root` if needed.
  explicit SharedDirStore(std::filesystem::path root);

  [[nodiscard]] std::unique_ptr<StagedFile> stage() const override;
  [[nodiscard]] std::unique_ptr<StagedFile> adopt(std::filesystem::path finished) const override;
  [[nodiscard]] std::unique_ptr<ReadableFile> open(const std::string& key) const override;
  bool remove(const std::string& key) const override;
  [[nodiscard]] std::vector<std::string> keys() const override;
  /// Removes uploads/*.part named for this host whose process is gone (or is this one, as
  /// a restarted container has the pid its previous run had), and those named before
  /// names carried a host (written by a single node). Another node's files are its own.
  int removeAbandonedStaging() const override;
  /// Bytes free for an unprivileged writer on the folder's file system.
  [[nodiscard]] std::uintmax_t freeBytes() const override;

  [[nodiscard]] const std::filesystem::path& root() const { return root_; }
  [[nodiscard]] std::filesystem::path scansDir() const { return root_ / "scans"; }
  [[nodiscard]] std::filesystem::path uploadsDir() const { return root_ / "uploads"; }
  /// The file a key names: its file name in scans/, so that the same folder reached by
  /// another path (absolute, a symlink, a restored copy) still finds it (rows written before
  /// keys were relative hold the data dir as it then was).
  [[nodiscard]] std::filesystem::path resolve(const std::string& key) const;

 private:
  std::filesystem::path root_;
};

/// "<host>.<pid>.": how this process's staged files begin (the host's name made safe for a
/// file name).
[[nodiscard]] std::string stagingPrefix();

}  // namespace towerscan::storage
