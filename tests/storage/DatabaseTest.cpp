#include "storage/Database.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::storage {
namespace {

TEST(DatabaseTest, OpensInWalModeAndMigratesOnce) {
  testing::TempDir dir;
  Database db((dir / "t.db").string());
  EXPECT_EQ(db.journalMode(), "wal");
  const int first = db.migrate();
  EXPECT_GE(first, 1);
  EXPECT_EQ(db.schemaVersion(), first);
  EXPECT_EQ(db.migrate(), 0);
  EXPECT_EQ(db.schemaVersion(), first);
}

TEST(DatabaseTest, MigrationsSurviveReopen) {
  testing::TempDir dir;
  const auto path = (dir / "t.db").string();
  int version = 0;
  {
    Database db(path);
    db.migrate();
    version = db.schemaVersion();
  }
  Database again(path);
  EXPECT_EQ(again.migrate(), 0);
  EXPECT_EQ(again.schemaVersion(), version);
}

TEST(DatabaseTest, BoundTextIsNeverParsedAsSql) {
  testing::TempDir dir;
  Database db((dir / "t.db").string());
  db.exec("CREATE TABLE t (name TEXT)");
  const std::string hostile = "x'); DROP TABLE t; --";
  Statement(db, "INSERT INTO t (name) VALUES (?)").bind(1, hostile).run();
  Statement s(db, "SELECT name FROM t");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.text(0), hostile);
}

TEST(DatabaseTest, TransactionRollsBackWhenNotCommitted) {
  testing::TempDir dir;
  Database db((dir / "t.db").string());
  db.exec("CREATE TABLE t (v INTEGER)");
  {
    Transaction tx(db);
    Statement(db, "INSERT INTO t VALUES (?)").bind(1, 7).run();
  }
  Statement s(db, "SELECT COUNT(*) FROM t");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.integer(0), 0);
}

TEST(DatabaseTest, ConstraintViolationsAreRecognised) {
  testing::TempDir dir;
  Database db((dir / "t.db").string());
  db.exec("CREATE TABLE t (v INTEGER UNIQUE)");
  Statement(db, "INSERT INTO t VALUES (?)").bind(1, 1).run();
  try {
    Statement(db, "INSERT INTO t VALUES (?)").bind(1, 1).run();
    FAIL() << "expected a constraint error";
  } catch (const DbError& e) {
    EXPECT_TRUE(e.isConstraint());
  }
}

}  // namespace
}  // namespace towerscan::storage
