// The data dir's lock: exclusive for a SQLite server, shared by the nodes on PostgreSQL.
#include "storage/DataLock.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::storage {
namespace {

using Mode = DataLock::Mode;

TEST(DataLock, NodesShareTheFolderAndOnlyTheFirstAloneMaySweep) {
  const testing::TempDir dir;
  DataLock first(dir.path(), Mode::Shared);
  EXPECT_TRUE(first.alone());
  first.share();
  EXPECT_FALSE(first.alone());
  const DataLock second(dir.path(), Mode::Shared);
  EXPECT_FALSE(second.alone());
  // A SQLite server is kept out while nodes share the folder.
  EXPECT_THROW(DataLock(dir.path(), Mode::Exclusive), DataDirInUse);
}

TEST(DataLock, ASqliteServersFolderRefusesANodeNamingWhy) {
  const testing::TempDir dir;
  DataLock server(dir.path(), Mode::Exclusive);
  server.share();  // no effect on an exclusive lock
  EXPECT_TRUE(server.alone());
  try {
    const DataLock node(dir.path(), Mode::Shared);
    FAIL() << "a node shared a SQLite server's folder";
  } catch (const DataDirInUse& e) {
    EXPECT_NE(std::string(e.what()).find("SQLite"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DataLock(dir.path(), Mode::Exclusive), DataDirInUse);
}

}  // namespace
}  // namespace towerscan::storage
