#include "storage/Database.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace towerscan::storage {
namespace {

TEST(DatabaseTest, SqliteOpensInWalMode) {
  testing::TempDir dir;
  Database db((dir / "t.db").string());
  EXPECT_EQ(db.journalMode(), "wal");
}

struct ConnectionTest : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  testing::TestDatabase database{GetParam(), dir / "t.db"};
  std::unique_ptr<Connection> opened = database.connect();
  Connection& db = *opened;
};

TEST_P(ConnectionTest, MigratesOnce) {
  EXPECT_EQ(db.backend(), GetParam());
  const int first = db.migrate();
  EXPECT_GE(first, 1);
  EXPECT_EQ(db.schemaVersion(), first);
  EXPECT_EQ(db.migrate(), 0);
  EXPECT_EQ(db.schemaVersion(), first);
}

TEST_P(ConnectionTest, MigrationsSurviveReopen) {
  db.migrate();
  const int version = db.schemaVersion();
  opened.reset();
  const auto again = database.connect();
  EXPECT_EQ(again->migrate(), 0);
  EXPECT_EQ(again->schemaVersion(), version);
}

TEST_P(ConnectionTest, BoundTextIsNeverParsedAsSql) {
  db.exec("CREATE TABLE t (name TEXT)");
  const std::string hostile = "x'); DROP TABLE t; -- ? $1 ?2";
  Statement(db, "INSERT INTO t (name) VALUES (?)").bind(1, hostile).run();
  Statement s(db, "SELECT name FROM t WHERE name = ?1 OR name = '?'");
  s.bind(1, hostile);
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.text(0), hostile);
}

TEST_P(ConnectionTest, TextThatIsNotUtf8ReadsBackAsTheJsonAnswersShowIt) {
  db.exec("CREATE TABLE t (name TEXT)");
  // A client's file name: overlong '/', a surrogate, stray bytes, a truncated sequence.
  const std::vector<std::string> names = {"bad\xff\xfe.xyz",
                                          "\xC0\xAF",
                                          "\xED\xA0\x80",
                                          "\x80"
                                          "abc",
                                          "abc\xE2\x82",
                                          "\xE2\x82"
                                          "A",
                                          "Z\xC3\xBCrich \xF0\x9F\x97\xBC"};
  for (const std::string& name : names) {
    Statement(db, "INSERT INTO t (name) VALUES (?)").bind(1, name).run();
    Statement s(db, "SELECT name FROM t WHERE name = ?");
    s.bind(1, name);
    ASSERT_TRUE(s.step()) << "a look-up by the same bytes finds the row";
    const auto answer = [](const std::string& text) {
      return nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    };
    EXPECT_EQ(answer(s.text(0)), answer(name));
    if (GetParam() == Backend::Sqlite) {
      EXPECT_EQ(s.text(0), name) << "SQLite keeps the bytes";
    }
    db.exec("DELETE FROM t");
  }
}

TEST_P(ConnectionTest, NumbersAndBytesReadBackExactly) {
  db.exec(std::string("CREATE TABLE t (i BIGINT, r DOUBLE PRECISION, b ") +
          (GetParam() == Backend::Postgres ? "BYTEA)" : "BLOB)"));
  const std::string bytes("\0\x01\xff\\x'", 6);
  Statement(db, "INSERT INTO t (i, r, b) VALUES (?, ?, ?)")
      .bind(1, std::int64_t{-9007199254740993})
      .bind(2, 0.1 + 0.2)
      .bindBlob(3, bytes)
      .run();
  Statement s(db, "SELECT i, r, b FROM t");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.integer(0), -9007199254740993);
  EXPECT_EQ(s.real(1), 0.1 + 0.2);
  EXPECT_EQ(s.blob(2), bytes);
  EXPECT_FALSE(s.step());
}

TEST_P(ConnectionTest, TransactionRollsBackWhenNotCommitted) {
  db.exec("CREATE TABLE t (v INTEGER)");
  {
    Transaction tx(db);
    Statement(db, "INSERT INTO t VALUES (?)").bind(1, 7).run();
  }
  Statement s(db, "SELECT COUNT(*) FROM t");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.integer(0), 0);
  EXPECT_TRUE(db.healthy());
}

TEST_P(ConnectionTest, ConstraintViolationsAreRecognised) {
  db.exec("CREATE TABLE t (v INTEGER UNIQUE)");
  Statement(db, "INSERT INTO t VALUES (?)").bind(1, 1).run();
  try {
    Statement(db, "INSERT INTO t VALUES (?)").bind(1, 1).run();
    FAIL() << "expected a constraint error";
  } catch (const DbError& e) {
    EXPECT_TRUE(e.isConstraint());
    EXPECT_FALSE(e.isFull());
  }
}

TEST_P(ConnectionTest, ChangesCountsTheRowsOfTheLastStatement) {
  db.exec("CREATE TABLE t (v INTEGER)");
  for (int v = 1; v <= 3; ++v) Statement(db, "INSERT INTO t VALUES (?)").bind(1, v).run();
  Statement(db, "UPDATE t SET v = v + 10 WHERE v >= ?").bind(1, 2).run();
  EXPECT_EQ(db.changes(), 2);
}

INSTANTIATE_TEST_SUITE_P(Backends, ConnectionTest, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
