#pragma once
/// The fixture of an e2e suite run against both backends (TEST_P, instantiated with
/// bothBackends()): a temporary folder, its data dir, and the test's own database. On
/// PostgreSQL every server the test starts is given that database through
/// TOWERSCAN_DATABASE_URL, which its analysis processes inherit.

#include "tests/support/PostgresSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace towerscan::testing {

struct BackendTest : ::testing::TestWithParam<storage::Backend> {
  TempDir dir;
  std::filesystem::path data = dir / "var";
  TestDatabase database{GetParam(), data / "towerscan.db"};

  void SetUp() override {
    if (database.url().empty()) return;
    ::setenv("TOWERSCAN_DATABASE_URL", database.url().c_str(), 1);
    // On PostgreSQL a killed server's job is taken over when its lease lapses: keep it short.
    ::setenv("TOWERSCAN_JOB_LEASE_S", "3", 1);
  }
  void TearDown() override {
    ::unsetenv("TOWERSCAN_DATABASE_URL");
    ::unsetenv("TOWERSCAN_JOB_LEASE_S");
  }
  [[nodiscard]] bool sqlite() const { return GetParam() == storage::Backend::Sqlite; }
};

}  // namespace towerscan::testing
