#pragma once
/// The SQLite connection (the embedded default backend): WAL mode, a busy timeout,
/// foreign keys on. Connection.h holds the interface, Statement and Transaction.

#include "storage/Connection.h"

#include <string>

struct sqlite3;

namespace towerscan::storage {

/// How hard commits hit the disk. Full (the default) fsyncs the WAL on every commit,
/// so an answered upload survives a power cut; Normal survives only a process crash.
enum class Durability { Full, Normal };

/// One SQLite connection in WAL mode with a busy timeout. Not thread-safe: use one per
/// thread (Store keeps a pool).
class Database final : public Connection {
 public:
  Database(const std::string& path, Durability durability = Durability::Full);
  ~Database() override;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  [[nodiscard]] Backend backend() const override { return Backend::Sqlite; }
  void exec(const std::string& sql) override;
  [[nodiscard]] std::unique_ptr<Cursor> prepare(std::string_view sql) override;
  [[nodiscard]] int changes() const override;
  /// BEGIN IMMEDIATE: the write lock is taken at once.
  void begin() override;
  [[nodiscard]] bool healthy() const override;
  [[nodiscard]] std::string journalMode();

 private:
  sqlite3* db_ = nullptr;
};

}  // namespace towerscan::storage
