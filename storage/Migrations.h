#pragma once
/// The numbered schema migrations of each backend, oldest first. Never edit one that has
/// shipped: add the next number instead, to both sets (SQLite in Migrations.cpp, PostgreSQL
/// in PostgresMigrations.cpp), so that both reach the same version with the same tables
/// and columns (tests/storage/SchemaTest.cpp).

#include "storage/Connection.h"

#include <span>
#include <string_view>

namespace towerscan::storage {

struct Migration {
  int version;
  std::string_view sql;
};

[[nodiscard]] std::span<const Migration> sqliteMigrations();
[[nodiscard]] std::span<const Migration> postgresMigrations();
[[nodiscard]] std::span<const Migration> migrations(Backend backend);

}  // namespace towerscan::storage
