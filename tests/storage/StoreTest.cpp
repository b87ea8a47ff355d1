#include "storage/Store.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace towerscan::storage {
namespace {

struct StoreFixture : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  SharedDirStore data{dir.path()};
  testing::TestDatabase database{GetParam(), DataDir(dir.path()).databasePath()};
  std::unique_ptr<Store> opened = database.openStore();
  Store& store = *opened;

  std::pair<Id, Id> addScan(const std::string& tower, const std::string& segment,
                            std::optional<std::int64_t> order,
                            std::optional<std::string> key = std::nullopt) {
    NewScan scan{tower, segment, order, "mm", "ply", std::nullopt, 10, "00", std::move(key)};
    const ScanCreation created = testing::addScan(store, data, scan);
    return {created.scan_id, created.job_id};
  }
};

TEST_P(StoreFixture, OldAbsolutePathsAreRewrittenRelativeToTheDataFolderOnce) {
  const auto [scan_id, job_id] = addScan("T1", "S13", 13);
  // As rows were written before paths were relative.
  store.with([&](Connection& db) {
    Statement(db, "UPDATE scans SET file_path = ? WHERE id = ?")
        .bind(1, (dir / (std::to_string(scan_id) + ".ply")).string())
        .bind(2, scan_id)
        .run();
  });
  EXPECT_EQ(store.relativizeFilePaths(), 1);
  EXPECT_EQ(store.scan(scan_id)->file_path, "scans/" + std::to_string(scan_id) + ".ply");
  EXPECT_EQ(store.relativizeFilePaths(), 0);
}

TEST_P(StoreFixture, ScanCreatesTowerSegmentAndQueuedJob) {
  const auto [scan_id, job_id] = addScan("T1", "S13", 13);
  const auto scan = store.scan(scan_id);
  ASSERT_TRUE(scan);
  EXPECT_EQ(scan->tower, "T1");
  EXPECT_EQ(scan->segment, "S13");
  EXPECT_EQ(scan->order, 13);
  EXPECT_EQ(scan->file_path, "scans/" + std::to_string(scan_id) + ".ply");
  EXPECT_EQ(testing::readFile(data.resolve(scan->file_path)), "ply");
  const auto job = store.job(job_id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->state, JobState::Queued);
  EXPECT_EQ(job->scan_id, scan_id);
  ASSERT_EQ(store.towers().size(), 1u);
  EXPECT_EQ(store.towers()[0].segments, 1);
}

TEST_P(StoreFixture, HostileNamesAreStoredVerbatim) {
  const auto [scan_id, job_id] = addScan("../../etc", "'; DROP TABLE scans; --", 1);
  const auto scan = store.scan(scan_id);
  ASSERT_TRUE(scan);
  EXPECT_EQ(scan->tower, "../../etc");
  EXPECT_EQ(scan->segment, "'; DROP TABLE scans; --");
  EXPECT_TRUE(store.tower("../../etc"));
}

TEST_P(StoreFixture, IdempotencyKeyReplaysTheFirstScanAndStoresNoSecond) {
  const auto [scan_id, job_id] = addScan("T", "S", 1, "key-1");
  const auto first = store.scanForKey("key-1");
  ASSERT_TRUE(first);
  EXPECT_EQ(first->scan_id, scan_id);
  EXPECT_EQ(first->job_id, job_id);
  EXPECT_FALSE(store.scanForKey("other"));

  NewScan again{"T", "S", 1, "mm", "ply", std::nullopt, 10, "00", "key-1"};
  const ScanCreation replayed = testing::addScan(store, data, again);
  EXPECT_EQ(replayed.outcome, ScanCreation::Outcome::Replayed);
  EXPECT_EQ(replayed.scan_id, scan_id);
  EXPECT_EQ(replayed.job_id, job_id);
  again.sha256 = "11";
  const ScanCreation other_file = testing::addScan(store, data, again);
  EXPECT_EQ(other_file.outcome, ScanCreation::Outcome::Conflict);
  EXPECT_EQ(other_file.scan_id, scan_id);
  EXPECT_FALSE(store.scan(scan_id + 1));
  EXPECT_EQ(store.countJobs(std::nullopt), 1);
  // Neither repeat's file was kept.
  EXPECT_TRUE(std::filesystem::is_empty(data.uploadsDir()));
  EXPECT_FALSE(std::filesystem::exists(data.resolve(scanKey(scan_id + 1, "ply"))));
}

TEST_P(StoreFixture, OfConcurrentScansUnderOneKeyOneIsCreatedAndTheRestReplayIt) {
  constexpr int kUploads = 8;
  std::vector<ScanCreation> outcomes(kUploads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kUploads; ++i) {
    threads.emplace_back([&, i] {
      const NewScan scan{"T", "S", 1, "mm", "ply", std::nullopt, 10, "00", "key-race"};
      outcomes[static_cast<std::size_t>(i)] = testing::addScan(store, data, scan);
    });
  }
  for (auto& thread : threads) thread.join();
  const auto first = store.scanForKey("key-race");
  ASSERT_TRUE(first);
  int created = 0;
  for (const ScanCreation& outcome : outcomes) {
    created += outcome.outcome == ScanCreation::Outcome::Created ? 1 : 0;
    if (outcome.outcome != ScanCreation::Outcome::Created) {
      EXPECT_EQ(outcome.outcome, ScanCreation::Outcome::Replayed);
    }
    EXPECT_EQ(outcome.scan_id, first->scan_id);
    EXPECT_EQ(outcome.job_id, first->job_id);
  }
  EXPECT_EQ(created, 1);
  EXPECT_EQ(store.countJobs(std::nullopt), 1);
}

TEST_P(StoreFixture, QueueRunsOldestFirstThroughItsStates) {
  const auto first = addScan("T", "A", 1);
  const auto second = addScan("T", "B", 2);
  auto job = store.claimNextJob();
  ASSERT_TRUE(job);
  EXPECT_EQ(job->id, first.second);
  EXPECT_EQ(job->state, JobState::Running);
  EXPECT_EQ(job->attempts, 1);
  store.updateProgress(job->id, "planes", 0.4);
  EXPECT_DOUBLE_EQ(store.job(job->id)->progress, 0.4);
  EXPECT_EQ(store.job(job->id)->stage, "planes");
  store.completeJob(job->id, first.first, "{}", true, true);
  EXPECT_EQ(store.job(job->id)->state, JobState::Succeeded);
  EXPECT_EQ(store.analysis(first.first), "{}");

  auto next = store.claimNextJob();
  ASSERT_TRUE(next);
  EXPECT_EQ(next->id, second.second);
  store.failJob(next->id, "io.ply: truncated");
  EXPECT_EQ(store.job(next->id)->error, "io.ply: truncated");
  EXPECT_FALSE(store.claimNextJob());
  EXPECT_EQ(store.countJobs(JobState::Failed), 1);
  EXPECT_EQ(store.jobs(JobState::Succeeded, 10, 0).size(), 1u);
  EXPECT_EQ(store.jobs(std::nullopt, 1, 1).at(0).id, second.second);
}

TEST_P(StoreFixture, CancelRetryAndWrongStates) {
  const auto [scan_id, job_id] = addScan("T", "A", 1);
  EXPECT_EQ(store.requestCancel(job_id), JobChange::Done);
  EXPECT_EQ(store.job(job_id)->state, JobState::Cancelled);
  EXPECT_EQ(store.requestCancel(job_id), JobChange::WrongState);
  EXPECT_EQ(store.requestCancel(999), JobChange::NotFound);
  EXPECT_EQ(store.retryJob(job_id), JobChange::Done);
  EXPECT_EQ(store.job(job_id)->state, JobState::Queued);
  EXPECT_EQ(store.retryJob(job_id), JobChange::WrongState);

  const auto running = store.claimNextJob();
  ASSERT_TRUE(running);
  EXPECT_EQ(store.requestCancel(job_id), JobChange::Done);
  EXPECT_EQ(store.job(job_id)->state, JobState::Running);
  EXPECT_TRUE(store.cancelRequested(job_id));
  store.markCancelled(job_id);
  EXPECT_EQ(store.job(job_id)->state, JobState::Cancelled);
  EXPECT_FALSE(store.cancelRequested(job_id));
}

TEST_P(StoreFixture, RunningJobsAreRequeuedAtStart) {
  const auto [scan_id, job_id] = addScan("T", "A", 1);
  ASSERT_TRUE(store.claimNextJob());
  {
    // A second process opening the same database: what a restart after kill -9 sees.
    const auto restarted = database.openStore();
    EXPECT_EQ(restarted->requeueRunningJobs(), 1);
    EXPECT_EQ(restarted->job(job_id)->state, JobState::Queued);
    EXPECT_EQ(restarted->requeueRunningJobs(), 0);
  }
  const auto again = store.claimNextJob();
  ASSERT_TRUE(again);
  EXPECT_EQ(again->attempts, 2);
}

TEST_P(StoreFixture, AdjacentSegmentsPairLowerOrderAsUpperScan) {
  const auto s13 = addScan("T", "S13", 13);
  const auto s14 = addScan("T", "S14", 14);
  const auto other = addScan("U", "S12", 12);
  EXPECT_TRUE(store.adjacentPairs(s14.first).empty());  // nothing analysed yet
  store.completeJob(s13.second, s13.first, "{}", true, true);
  store.completeJob(other.second, other.first, "{}", true, true);
  const auto pairs = store.adjacentPairs(s14.first);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::pair(s13.first, s14.first));
  store.completeJob(s14.second, s14.first, "{}", true, true);
  const auto from_below = store.adjacentPairs(s13.first);
  ASSERT_EQ(from_below.size(), 1u);
  EXPECT_EQ(from_below[0], std::pair(s13.first, s14.first));
}

TEST_P(StoreFixture, ChecksMoveFromPendingToReport) {
  const auto a = addScan("T", "A", 1);
  const auto b = addScan("T", "B", 2);
  const Id id = store.createCheck(a.first, b.first, 10.0, false);
  EXPECT_TRUE(store.checkExists(a.first, b.first));
  EXPECT_FALSE(store.checkExists(b.first, a.first));
  EXPECT_EQ(store.check(id)->state, CheckState::Pending);
  EXPECT_EQ(store.unfinishedChecks(b.first).size(), 1u);
  store.finishCheck(id, "{\"max_error_mm\":1}");
  EXPECT_EQ(store.check(id)->state, CheckState::Succeeded);
  EXPECT_TRUE(store.unfinishedChecks(b.first).empty());
  const auto tower = store.tower("T");
  ASSERT_TRUE(tower);
  EXPECT_EQ(store.checksOfTower(tower->id).size(), 1u);
  EXPECT_TRUE(store.ping());
}

TEST_P(StoreFixture, ScansKeepTheirDesignXAndChecksTheirPlacement) {
  NewScan scan{"T1", "S13", 13, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
  scan.design_x = "0.8,-0.6,0";
  const Id hinted = testing::addScan(store, data, scan).scan_id;
  EXPECT_EQ(store.scan(hinted)->design_x, "0.8,-0.6,0");
  const Id plain = addScan("T1", "S14", 14).first;
  EXPECT_FALSE(store.scan(plain)->design_x.has_value());

  const Id seated = store.createCheck(hinted, plain, 10.0, true);
  EXPECT_EQ(store.check(seated)->mode, "seated");
  EXPECT_EQ(store.check(seated)->rule, "least_squares_corners");
  EXPECT_DOUBLE_EQ(store.check(seated)->contact_gap_mm, 0.5);
  const Id site = store.createCheck(hinted, plain, 10.0, false, {"site", "minimax_corners", 0.3});
  EXPECT_EQ(store.check(site)->mode, "site");
  EXPECT_EQ(store.check(site)->rule, "minimax_corners");
  EXPECT_DOUBLE_EQ(store.check(site)->contact_gap_mm, 0.3);
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreFixture, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
