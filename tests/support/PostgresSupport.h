#pragma once
/// A real PostgreSQL 15 for the tests (tests/support/postgres.sh). Under ctest it is the one
/// server the `postgres` fixture started for the whole run (TOWERSCAN_TEST_POSTGRES names
/// its URL file); a test binary run alone starts its own on first use and stops it at exit.
/// Each test gets a fresh database of its own.

#include "storage/Store.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace towerscan::storage {
/// How gtest prints a backend parameter (and ctest names its tests).
inline void PrintTo(Backend backend, std::ostream* out) {
  *out << (backend == Backend::Postgres ? "postgres" : "sqlite");
}
}  // namespace towerscan::storage

namespace towerscan::testing {

/// Both backends, for INSTANTIATE_TEST_SUITE_P.
inline auto bothBackends() {
  return ::testing::Values(storage::Backend::Sqlite, storage::Backend::Postgres);
}

/// "Sqlite" or "Postgres": the suffix of each parameterised test's name.
std::string backendName(const ::testing::TestParamInfo<storage::Backend>& info);

/// A fresh, empty database of `backend` for one test: the SQLite file at `sqlite_path`, or a
/// new database on the run's PostgreSQL, dropped on destruction.
class TestDatabase {
 public:
  TestDatabase(storage::Backend backend, std::filesystem::path sqlite_path);
  ~TestDatabase();
  TestDatabase(const TestDatabase&) = delete;
  TestDatabase& operator=(const TestDatabase&) = delete;

  [[nodiscard]] storage::Backend backend() const { return backend_; }
  /// One more connection to it (not migrated).
  [[nodiscard]] std::unique_ptr<storage::Connection> connect() const;
  /// A Store on it (migrating it); call again for a restarted server's.
  [[nodiscard]] std::unique_ptr<storage::Store> openStore() const;
  /// `towerscan serve --database`'s value: the PostgreSQL URL, empty for SQLite.
  [[nodiscard]] const std::string& url() const { return url_; }
  /// The first column of each row of `sql`, as text, on either backend: what a server
  /// stored, read as another client would.
  [[nodiscard]] std::vector<std::string> column(const std::string& sql) const;
  /// SELECT COUNT(*) FROM `table`.
  [[nodiscard]] std::int64_t rows(const std::string& table) const;

 private:
  storage::Backend backend_;
  std::filesystem::path sqlite_path_;
  std::string name_;
  std::string url_;
};

}  // namespace towerscan::testing
