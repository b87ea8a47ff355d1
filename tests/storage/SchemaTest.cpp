// Both backends' migrations reach the same version and the same logical schema: tables,
// columns in order with their kind and nullability, and the unique keys.
#include "storage/Migrations.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <vector>

namespace towerscan::storage {
namespace {

struct Schema {
  /// table → "column kind null|not-null", in column order.
  std::map<std::string, std::vector<std::string>> columns;
  /// "table(column,column)" for every primary key and unique constraint.
  std::set<std::string> unique_keys;
};

// A comma-separated list (appended: GCC 12 flags "," + string).
void append(std::string& list, const std::string& item) {
  if (!list.empty()) list += ',';
  list += item;
}

std::string kind(std::string type) {
  for (char& c : type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (type == "integer" || type == "bigint") return "integer";
  if (type == "real" || type == "double precision") return "real";
  if (type == "blob" || type == "bytea") return "blob";
  return type;
}

Schema sqliteSchema(Connection& db) {
  Schema schema;
  std::vector<std::string> tables;
  Statement list(db,
                 "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE "
                 "'sqlite_%' ORDER BY name");
  while (list.step()) tables.push_back(list.text(0));
  for (const std::string& table : tables) {
    std::map<std::int64_t, std::string> primary_key;
    Statement columns(db, "SELECT name, type, \"notnull\", pk FROM pragma_table_info(?)");
    columns.bind(1, table);
    while (columns.step()) {
      // A primary key column is never NULL, whatever SQLite's notnull says.
      const bool not_null = columns.integer(2) != 0 || columns.integer(3) != 0;
      schema.columns[table].push_back(columns.text(0) + " " + kind(columns.text(1)) +
                                      (not_null ? " not-null" : " null"));
      if (columns.integer(3) != 0) primary_key[columns.integer(3)] = columns.text(0);
    }
    if (!primary_key.empty()) {
      std::string key;
      for (const auto& [position, column] : primary_key) append(key, column);
      schema.unique_keys.insert(table + "(" + key + ")");
    }
    Statement indexes(db,
                      "SELECT l.name, i.name FROM pragma_index_list(?1) l "
                      "JOIN pragma_index_info(l.name) i WHERE l.\"unique\" = 1 AND l.origin = 'u' "
                      "ORDER BY l.name, i.seqno");
    indexes.bind(1, table);
    std::map<std::string, std::string> keys;
    while (indexes.step()) {
      append(keys[indexes.text(0)], indexes.text(1));
    }
    for (const auto& [name, key] : keys) schema.unique_keys.insert(table + "(" + key + ")");
  }
  return schema;
}

Schema postgresSchema(Connection& db) {
  Schema schema;
  Statement columns(db,
                    "SELECT table_name, column_name, data_type, is_nullable "
                    "FROM information_schema.columns WHERE table_schema = current_schema() "
                    "ORDER BY table_name, ordinal_position");
  while (columns.step()) {
    schema.columns[columns.text(0)].push_back(columns.text(1) + " " + kind(columns.text(2)) +
                                              (columns.text(3) == "NO" ? " not-null" : " null"));
  }
  Statement keys(db,
                 "SELECT t.relname, string_agg(a.attname, ',' ORDER BY k.position) "
                 "FROM pg_index x JOIN pg_class t ON t.oid = x.indrelid "
                 "JOIN pg_namespace n ON n.oid = t.relnamespace "
                 "CROSS JOIN LATERAL unnest(x.indkey::int2[]) WITH ORDINALITY AS k(attnum, "
                 "position) JOIN pg_attribute a ON a.attrelid = t.oid AND a.attnum = k.attnum "
                 "WHERE x.indisunique AND n.nspname = current_schema() "
                 "GROUP BY t.relname, x.indexrelid");
  while (keys.step()) schema.unique_keys.insert(keys.text(0) + "(" + keys.text(1) + ")");
  return schema;
}

TEST(SchemaTest, BothBackendsReachTheSameVersionAndSchema) {
  ASSERT_EQ(sqliteMigrations().size(), postgresMigrations().size());
  for (std::size_t i = 0; i < sqliteMigrations().size(); ++i) {
    EXPECT_EQ(sqliteMigrations()[i].version, postgresMigrations()[i].version);
  }
  testing::TempDir dir;
  const testing::TestDatabase sqlite(Backend::Sqlite, dir / "t.db");
  const testing::TestDatabase postgres(Backend::Postgres, {});
  const auto lite = sqlite.connect();
  const auto pg = postgres.connect();
  lite->migrate();
  pg->migrate();
  EXPECT_EQ(lite->schemaVersion(), sqliteMigrations().back().version);
  EXPECT_EQ(pg->schemaVersion(), lite->schemaVersion());

  const Schema a = sqliteSchema(*lite);
  const Schema b = postgresSchema(*pg);
  EXPECT_EQ(a.columns, b.columns);
  EXPECT_EQ(a.unique_keys, b.unique_keys);
  // The comparison sees the constraints the service relies on.
  EXPECT_TRUE(a.unique_keys.count("scans(idempotency_key)"));
  EXPECT_TRUE(a.unique_keys.count("segments(tower_id,name)"));
  EXPECT_TRUE(a.columns.count("assembly_checks"));
}

}  // namespace
}  // namespace towerscan::storage
