#pragma once
/// A thin RAII layer over one SQLite connection: prepared statements only, every
/// value bound, numbered migrations run at open.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace towerscan::storage {

/// A database failure (I/O, constraint, corrupt file); `code` is SQLite's extended result code.
class DbError : public std::runtime_error {
 public:
  DbError(const std::string& message, int code) : std::runtime_error(message), code_(code) {}
  [[nodiscard]] int code() const { return code_; }
  /// True for UNIQUE / PRIMARY KEY violations.
  [[nodiscard]] bool isConstraint() const;
  /// True for SQLITE_FULL: the database's disk (or its page limit) is full.
  [[nodiscard]] bool isFull() const;

 private:
  int code_;
};

class Database;

/// One prepared statement. Bind parameters by 1-based index, then step().
/// Not thread-safe; belongs to the connection that prepared it.
class Statement {
 public:
  Statement(Database& db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  Statement& bind(int index, const char* text) { return bind(index, std::string_view(text)); }
  Statement& bind(int index, const std::string& text) {
    return bind(index, std::string_view(text));
  }
  Statement& bindNull(int index);
  /// Binds raw bytes as a BLOB.
  Statement& bindBlob(int index, std::string_view bytes);
  template <typename T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bindNull(index);
  }

  /// Runs one step: true when a row is available, false when done.
  bool step();
  /// Steps to completion, for statements without rows.
  void run();
  void reset();

  [[nodiscard]] bool isNull(int column) const;
  [[nodiscard]] std::int64_t integer(int column) const;
  [[nodiscard]] double real(int column) const;
  [[nodiscard]] std::string text(int column) const;
  /// A BLOB column's bytes (empty for NULL).
  [[nodiscard]] std::string blob(int column) const;
  [[nodiscard]] std::optional<std::string> optionalText(int column) const;
  [[nodiscard]] std::optional<std::int64_t> optionalInteger(int column) const;

 private:
  Database& db_;
  sqlite3_stmt* stmt_ = nullptr;
};

/// How hard commits hit the disk. Full (the default) fsyncs the WAL on every commit,
/// so an answered upload survives a power cut; Normal survives only a process crash.
enum class Durability { Full, Normal };

/// One SQLite connection in WAL mode with a busy timeout. Not thread-safe: use one per
/// thread (Store keeps a pool).
class Database {
 public:
  Database(const std::string& path, Durability durability = Durability::Full);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  /// Runs SQL without parameters (pragmas, DDL, BEGIN/COMMIT).
  void exec(const std::string& sql);
  [[nodiscard]] std::int64_t lastInsertId() const;
  [[nodiscard]] int changes() const;
  [[nodiscard]] sqlite3* handle() { return db_; }
  [[nodiscard]] std::string journalMode();

  /// Applies the migrations newer than schema_version, each in its own transaction.
  /// Returns how many ran; running it again is a no-op.
  int migrate();
  [[nodiscard]] int schemaVersion();

 private:
  sqlite3* db_ = nullptr;
};

/// BEGIN IMMEDIATE … COMMIT; rolls back when destroyed uncommitted (an exception).
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace towerscan::storage
