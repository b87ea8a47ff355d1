#pragma once
/// The PostgreSQL connection (libpq), selected by a postgresql:// URL. Statements are
/// prepared once per connection (named, by their SQL) and run with bound parameters;
/// Store's `?`/`?N` placeholders become `$N`.

#include "storage/Connection.h"

#include <map>
#include <string>

struct pg_conn;

namespace towerscan::storage {

/// True for a URL that names a PostgreSQL database (postgresql:// or postgres://).
[[nodiscard]] bool isPostgresUrl(std::string_view url);

/// SQL with its parameters written as PostgreSQL's `$N`, and how many there are.
struct PostgresSql {
  std::string text;
  int parameters = 0;
};

/// `sql` with SQLite's `?` (the next number) and `?N` parameters written as `$N`; quoted
/// strings and identifiers are left as they are.
[[nodiscard]] PostgresSql postgresParameters(std::string_view sql);

class PostgresDatabase final : public Connection {
 public:
  /// Connects to `url` (a libpq connection URI). Throws DbError naming the reason, never
  /// the URL (it may hold a password).
  explicit PostgresDatabase(const std::string& url);
  ~PostgresDatabase() override;
  PostgresDatabase(const PostgresDatabase&) = delete;
  PostgresDatabase& operator=(const PostgresDatabase&) = delete;

  [[nodiscard]] Backend backend() const override { return Backend::Postgres; }
  void exec(const std::string& sql) override;
  [[nodiscard]] std::unique_ptr<Cursor> prepare(std::string_view sql) override;
  [[nodiscard]] int changes() const override { return changes_; }
  /// BEGIN, then a transaction-level advisory lock every writer takes: SQLite's single
  /// writer, so each read-then-write transaction behaves as it does there.
  void begin() override;
  [[nodiscard]] bool healthy() const override;

  /// Called by this connection's cursors.
  void setChanges(int changes) { changes_ = changes; }
  [[nodiscard]] pg_conn* handle() { return conn_; }
  /// The name of `sql`'s prepared statement on this connection, preparing it the first time.
  const std::string& preparedName(const std::string& sql);

 private:
  pg_conn* conn_ = nullptr;
  int changes_ = 0;
  std::map<std::string, std::string, std::less<>> prepared_;
};

}  // namespace towerscan::storage
