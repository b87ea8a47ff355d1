#pragma once
/// One connection to the records' database, SQLite (Database.h) or PostgreSQL
/// (PostgresDatabase.h), behind one interface: prepared statements only, every value bound,
/// each backend's numbered migrations run at open. Store's SQL is written once for both:
/// `?` or `?N` parameters, and the few differences asked of Connection::backend().

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace towerscan::storage {

enum class Backend { Sqlite, Postgres };

/// A database failure (I/O, constraint, corrupt file, lost server).
class DbError : public std::runtime_error {
 public:
  enum class Kind { Other, Constraint, Full };
  /// `code` is SQLite's extended result code, which gives the kind.
  DbError(const std::string& message, int code);
  /// A PostgreSQL failure, classified by its SQLSTATE.
  DbError(const std::string& message, Kind kind)
      : std::runtime_error(message), code_(0), kind_(kind) {}
  /// SQLite's extended result code; 0 for PostgreSQL.
  [[nodiscard]] int code() const { return code_; }
  /// True for a violated constraint (UNIQUE, PRIMARY KEY, CHECK, foreign key).
  [[nodiscard]] bool isConstraint() const { return kind_ == Kind::Constraint; }
  /// True when the database's disk (or SQLite's page limit) is full.
  [[nodiscard]] bool isFull() const { return kind_ == Kind::Full; }

 private:
  int code_;
  Kind kind_;
};

/// A backend's prepared statement. Used through Statement.
class Cursor {
 public:
  virtual ~Cursor() = default;
  virtual void bind(int index, std::int64_t value) = 0;
  virtual void bind(int index, double value) = 0;
  virtual void bind(int index, std::string_view text) = 0;
  virtual void bindNull(int index) = 0;
  virtual void bindBlob(int index, std::string_view bytes) = 0;
  virtual bool step() = 0;
  virtual void reset() = 0;
  [[nodiscard]] virtual bool isNull(int column) const = 0;
  [[nodiscard]] virtual std::int64_t integer(int column) const = 0;
  [[nodiscard]] virtual double real(int column) const = 0;
  [[nodiscard]] virtual std::string text(int column) const = 0;
  [[nodiscard]] virtual std::string blob(int column) const = 0;
};

/// One database connection. Not thread-safe: use one per thread (Store keeps a pool).
class Connection {
 public:
  virtual ~Connection() = default;
  [[nodiscard]] virtual Backend backend() const = 0;
  /// Runs SQL without parameters (DDL, BEGIN/COMMIT).
  virtual void exec(const std::string& sql) = 0;
  [[nodiscard]] virtual std::unique_ptr<Cursor> prepare(std::string_view sql) = 0;
  /// Rows changed by the last INSERT, UPDATE or DELETE.
  [[nodiscard]] virtual int changes() const = 0;
  /// Starts a write transaction that excludes every other writer until it ends, as SQLite's
  /// BEGIN IMMEDIATE does: a read inside it sees every earlier commit and nothing can change
  /// between that read and the transaction's writes.
  virtual void begin() = 0;
  /// False once the connection is lost or left inside a transaction: the pool drops it.
  [[nodiscard]] virtual bool healthy() const = 0;

  /// Applies the backend's migrations newer than schema_version, each in its own write
  /// transaction. Returns how many ran; running it again is a no-op.
  int migrate();
  [[nodiscard]] int schemaVersion();
};

/// One prepared statement. Bind parameters by 1-based index, then step().
/// Not thread-safe; belongs to the connection that prepared it.
class Statement {
 public:
  Statement(Connection& db, std::string_view sql) : cursor_(db.prepare(sql)) {}

  Statement& bind(int index, std::int64_t value) {
    cursor_->bind(index, value);
    return *this;
  }
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, double value) {
    cursor_->bind(index, value);
    return *this;
  }
  Statement& bind(int index, std::string_view text) {
    cursor_->bind(index, text);
    return *this;
  }
  Statement& bind(int index, const char* text) { return bind(index, std::string_view(text)); }
  Statement& bind(int index, const std::string& text) {
    return bind(index, std::string_view(text));
  }
  Statement& bindNull(int index) {
    cursor_->bindNull(index);
    return *this;
  }
  /// Binds raw bytes as a BLOB (BYTEA).
  Statement& bindBlob(int index, std::string_view bytes) {
    cursor_->bindBlob(index, bytes);
    return *this;
  }
  template <typename T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bindNull(index);
  }

  /// Runs one step: true when a row is available, false when done.
  bool step() { return cursor_->step(); }
  /// Steps to completion, for statements without rows.
  void run() {
    while (step()) {
    }
  }
  void reset() { cursor_->reset(); }

  [[nodiscard]] bool isNull(int column) const { return cursor_->isNull(column); }
  [[nodiscard]] std::int64_t integer(int column) const { return cursor_->integer(column); }
  [[nodiscard]] double real(int column) const { return cursor_->real(column); }
  [[nodiscard]] std::string text(int column) const { return cursor_->text(column); }
  /// A BLOB column's bytes (empty for NULL).
  [[nodiscard]] std::string blob(int column) const { return cursor_->blob(column); }
  [[nodiscard]] std::optional<std::string> optionalText(int column) const {
    if (isNull(column)) return std::nullopt;
    return text(column);
  }
  [[nodiscard]] std::optional<std::int64_t> optionalInteger(int column) const {
    if (isNull(column)) return std::nullopt;
    return integer(column);
  }

 private:
  std::unique_ptr<Cursor> cursor_;
};

/// Connection::begin … COMMIT; rolls back when destroyed uncommitted (an exception).
class Transaction {
 public:
  explicit Transaction(Connection& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& db_;
  bool done_ = false;
};

}  // namespace towerscan::storage
