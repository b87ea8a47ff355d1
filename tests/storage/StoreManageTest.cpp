// Deleting scans, which checks are current, and pairing by the next existing order.
#include "storage/Store.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::storage {
namespace {

struct ManageFixture : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  SharedDirStore data{dir.path()};
  testing::TestDatabase database{GetParam(), DataDir(dir.path()).databasePath()};
  std::unique_ptr<Store> opened = database.openStore();
  Store& store = *opened;

  std::pair<Id, Id> addScan(const std::string& segment, std::optional<std::int64_t> order) {
    NewScan scan{"T", segment, order, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
    const ScanCreation created = testing::addScan(store, data, scan);
    return {created.scan_id, created.job_id};
  }
  void analyse(const std::pair<Id, Id>& scan) {
    store.completeJob(scan.second, scan.first, "{}", true, true);
  }
};

// Orders 10 and 20 are neighbours when nothing lies between; 15 comes between them later.
TEST_P(ManageFixture, ChecksPairTheNextExistingOrder) {
  const auto s10 = addScan("S10", 10);
  const auto s20 = addScan("S20", 20);
  const auto s40 = addScan("S40", 40);
  for (const auto& s : {s10, s20, s40}) analyse(s);
  auto pairs = store.adjacentPairs(s20.first);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], std::pair(s10.first, s20.first));
  EXPECT_EQ(pairs[1], std::pair(s20.first, s40.first));
  // A segment between them, not analysed yet, is the neighbour now: no pair until it is.
  const auto s15 = addScan("S15", 15);
  pairs = store.adjacentPairs(s10.first);
  EXPECT_TRUE(pairs.empty());
  analyse(s15);
  pairs = store.adjacentPairs(s10.first);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::pair(s10.first, s15.first));
}

TEST_P(ManageFixture, AReScanSupersedesTheChecksOfTheOldScan) {
  const auto a = addScan("A", 1);
  const auto b = addScan("B", 2);
  const Id old_check = store.createCheck(a.first, b.first, 10.0, true);
  EXPECT_TRUE(store.check(old_check)->current);
  const auto b2 = addScan("B", 2);
  const Id new_check = store.createCheck(a.first, b2.first, 10.0, true);
  EXPECT_FALSE(store.check(old_check)->current);
  EXPECT_TRUE(store.check(new_check)->current);
  // Deleting the re-scan makes the old check current again.
  EXPECT_EQ(store.deleteScan(b2.first).outcome, ScanDeletion::Outcome::Done);
  EXPECT_TRUE(store.check(old_check)->current);
  EXPECT_FALSE(store.check(new_check));
}

TEST_P(ManageFixture, DeleteTakesJobsAnalysisChecksAndNamesTheFiles) {
  const auto a = addScan("A", 1);
  const auto b = addScan("B", 2);
  analyse(a);
  analyse(b);
  const float xy[2] = {1.0F, 2.0F};
  store.putFaceSamples(a.first, xy, xy);
  const Id check = store.createCheck(a.first, b.first, 10.0, false);
  const ScanDeletion gone = store.deleteScan(a.first);
  EXPECT_EQ(gone.outcome, ScanDeletion::Outcome::Done);
  EXPECT_EQ(gone.jobs, 1);
  EXPECT_EQ(gone.checks, 1);
  ASSERT_EQ(gone.files.size(), 1u);
  EXPECT_EQ(gone.files[0], "scans/" + std::to_string(a.first) + ".ply");
  EXPECT_FALSE(store.scan(a.first));
  EXPECT_FALSE(store.job(a.second));
  EXPECT_FALSE(store.analysis(a.first));
  EXPECT_FALSE(store.faceSample(a.first, "upper"));
  EXPECT_FALSE(store.check(check));
  EXPECT_TRUE(store.scan(b.first));
  EXPECT_EQ(store.deleteScan(a.first).outcome, ScanDeletion::Outcome::NotFound);
}

TEST_P(ManageFixture, DeleteIsRefusedWhileAJobRunsAndAllowedOnceCancelled) {
  const auto a = addScan("A", 1);
  const auto running = store.claimNextJob();
  ASSERT_TRUE(running);
  const ScanDeletion refused = store.deleteScan(a.first);
  EXPECT_EQ(refused.outcome, ScanDeletion::Outcome::JobRunning);
  EXPECT_EQ(refused.running_job, a.second);
  EXPECT_TRUE(refused.files.empty());
  EXPECT_TRUE(store.scan(a.first));
  EXPECT_EQ(store.requestCancel(a.second), JobChange::Done);
  store.markCancelled(a.second);
  EXPECT_EQ(store.deleteScan(a.first).outcome, ScanDeletion::Outcome::Done);
}

INSTANTIATE_TEST_SUITE_P(Backends, ManageFixture, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
