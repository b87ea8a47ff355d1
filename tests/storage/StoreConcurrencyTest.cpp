// Two Stores on one database (two server processes, or two nodes on PostgreSQL) racing on
// the queue and the automatic checks, and sharing the queue by job leases.
#include "storage/Store.h"

#include "storage/JobListener.h"
#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <thread>
#include <vector>

namespace towerscan::storage {
namespace {

// "S7" (appended: GCC 12 flags "S" + string).
std::string segmentName(char prefix, int number) {
  std::string name(1, prefix);
  name += std::to_string(number);
  return name;
}

struct ConcurrencyFixture : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  SharedDirStore data{dir.path()};
  testing::TestDatabase database{GetParam(), DataDir(dir.path()).databasePath()};
  std::unique_ptr<Store> node_a = database.openStore();
  std::unique_ptr<Store> node_b = database.openStore();

  std::pair<Id, Id> addScan(const std::string& segment, std::int64_t order) {
    const NewScan scan{"T", segment, order, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
    const ScanCreation created = testing::addScan(*node_a, data, scan);
    return {created.scan_id, created.job_id};
  }
};

TEST_P(ConcurrencyFixture, EveryQueuedJobIsClaimedByExactlyOneWorker) {
  constexpr int kJobs = 24;
  std::vector<Id> queued;
  for (int i = 0; i < kJobs; ++i) queued.push_back(addScan(segmentName('S', i), i).second);
  std::mutex mutex;
  std::vector<Id> claimed;
  std::vector<std::thread> workers;
  for (int w = 0; w < 6; ++w) {
    workers.emplace_back([&, w] {
      Store& store = w % 2 == 0 ? *node_a : *node_b;
      while (const auto job = store.claimNextJob()) {
        EXPECT_EQ(job->state, JobState::Running);
        const std::lock_guard lock(mutex);
        claimed.push_back(job->id);
      }
    });
  }
  for (auto& worker : workers) worker.join();
  std::sort(claimed.begin(), claimed.end());
  EXPECT_EQ(claimed, queued);
  EXPECT_EQ(node_b->countJobs(JobState::Running), kJobs);
  EXPECT_EQ(node_b->countJobs(JobState::Queued), 0);
}

TEST_P(ConcurrencyFixture, AnAutomaticCheckOfAPairIsMadeOnceUnderARace) {
  const auto s13 = addScan("S13", 13);
  const auto s14 = addScan("S14", 14);
  std::vector<Id> ids(8);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    threads.emplace_back([&, i] {
      Store& store = i % 2 == 0 ? *node_a : *node_b;
      ids[i] = store.createCheck(s13.first, s14.first, 10.0, true);
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(std::count(ids.begin(), ids.end(), ids[0]), static_cast<long>(ids.size()));
  EXPECT_EQ(node_a->checksOfTower(node_a->tower("T")->id).size(), 1u);
  // A manual check of the same pair is a new one.
  EXPECT_NE(node_b->createCheck(s13.first, s14.first, 5.0, false), ids[0]);
}

TEST_P(ConcurrencyFixture, ACancelRacingAClaimEndsInOneConsistentState) {
  for (int round = 0; round < 10; ++round) {
    const Id job = addScan(segmentName('R', round), 100 + round).second;
    std::optional<JobRow> claimed;
    JobChange change = JobChange::NotFound;
    std::thread claimer([&] { claimed = node_a->claimNextJob(); });
    std::thread canceller([&] { change = node_b->requestCancel(job); });
    claimer.join();
    canceller.join();
    ASSERT_EQ(change, JobChange::Done);
    const JobRow row = *node_a->job(job);
    if (claimed) {
      // Claimed first: running with the cancel flag set for its runner to see.
      EXPECT_EQ(row.state, JobState::Running);
      EXPECT_TRUE(row.cancel_requested);
      node_a->markCancelled(job);
    } else {
      EXPECT_EQ(row.state, JobState::Cancelled);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, ConcurrencyFixture, testing::bothBackends(),
                         testing::backendName);

// Job leases across the two nodes: a lease in force keeps its job, a lapsed one is taken
// over and the attempt counted, the old holder writes nothing, and the attempt limit and a
// cancel end a lapsed job.
struct LeaseFixture : ConcurrencyFixture {};

using std::chrono::milliseconds;

JobClaim claimBy(const std::string& node, std::int64_t lease_ms, std::int64_t max_attempts = 3) {
  return JobClaim{node, lease_ms, max_attempts};
}

TEST_P(LeaseFixture, ALapsedLeaseIsTakenOverAndTheOldHolderWritesNothing) {
  const auto [scan_id, job_id] = addScan("A", 1);
  const auto first = node_a->claimNextJob(claimBy("a", 150));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->lease_owner, "a/1");
  // In force: the other node finds nothing to take.
  EXPECT_FALSE(node_b->claimNextJob(claimBy("b", 150)));
  std::this_thread::sleep_for(milliseconds(300));
  const auto second = node_b->claimNextJob(claimBy("b", 10'000));
  ASSERT_TRUE(second);
  EXPECT_EQ(second->id, job_id);
  EXPECT_EQ(second->attempts, 2);
  EXPECT_EQ(second->lease_owner, "b/2");

  const std::string old_holder = *first->lease_owner;
  EXPECT_EQ(node_a->renewLease(job_id, old_holder, 10'000), LeaseState::Lost);
  EXPECT_FALSE(node_a->updateProgress(job_id, "planes", 0.5, old_holder));
  EXPECT_FALSE(node_a->completeJob(job_id, scan_id, "{}", true, true, old_holder));
  EXPECT_FALSE(node_a->failJob(job_id, "stale", old_holder));
  EXPECT_FALSE(node_a->markCancelled(job_id, old_holder));
  EXPECT_FALSE(node_a->requeueJob(job_id, old_holder));
  EXPECT_FALSE(node_a->analysis(scan_id));
  const auto row = node_a->job(job_id);
  EXPECT_EQ(row->state, JobState::Running);
  EXPECT_EQ(row->lease_owner, "b/2");

  // The holder's writes go through.
  EXPECT_EQ(node_b->renewLease(job_id, "b/2", 10'000), LeaseState::Held);
  EXPECT_TRUE(node_b->updateProgress(job_id, "planes", 0.5, "b/2"));
  EXPECT_TRUE(node_b->completeJob(job_id, scan_id, "{}", true, true, "b/2"));
  EXPECT_EQ(node_a->job(job_id)->state, JobState::Succeeded);
  EXPECT_TRUE(node_a->analysis(scan_id));
}

TEST_P(LeaseFixture, ARenewedLeaseKeepsItsJob) {
  const auto job_id = addScan("A", 1).second;
  const auto held = node_a->claimNextJob(claimBy("a", 300));
  ASSERT_TRUE(held);
  for (int i = 0; i < 6; ++i) {
    std::this_thread::sleep_for(milliseconds(100));
    ASSERT_EQ(node_a->renewLease(job_id, *held->lease_owner, 300), LeaseState::Held);
    EXPECT_FALSE(node_b->claimNextJob(claimBy("b", 300)));
  }
  const auto until = node_b->msUntilNextLapse();
  ASSERT_TRUE(until);
  EXPECT_GT(*until, 0);
  EXPECT_LE(*until, 300);
  // A cancel asked on any node reaches the holder at its next renewal.
  EXPECT_EQ(node_b->requestCancel(job_id), JobChange::Done);
  EXPECT_EQ(node_a->renewLease(job_id, *held->lease_owner, 300), LeaseState::CancelRequested);
  EXPECT_TRUE(node_a->markCancelled(job_id, *held->lease_owner));
  EXPECT_EQ(node_b->job(job_id)->state, JobState::Cancelled);
  EXPECT_FALSE(node_b->msUntilNextLapse());
}

TEST_P(LeaseFixture, AfterTheAttemptLimitALapsedJobFailsWithTheReason) {
  const auto job_id = addScan("A", 1).second;
  ASSERT_TRUE(node_a->claimNextJob(claimBy("a", 50, 2)));
  std::this_thread::sleep_for(milliseconds(150));
  EXPECT_TRUE(node_b->expireLapsedJobs(2).empty());  // one attempt left
  const auto second = node_b->claimNextJob(claimBy("b", 50, 2));
  ASSERT_TRUE(second);
  EXPECT_EQ(second->attempts, 2);
  std::this_thread::sleep_for(milliseconds(150));
  // Out of attempts: not taken again, but ended.
  EXPECT_FALSE(node_a->claimNextJob(claimBy("a", 50, 2)));
  const auto ended = node_a->expireLapsedJobs(2);
  ASSERT_EQ(ended.size(), 1U);
  EXPECT_EQ(ended[0].id, job_id);
  EXPECT_EQ(ended[0].state, JobState::Failed);
  const auto row = node_b->job(job_id);
  EXPECT_EQ(row->state, JobState::Failed);
  EXPECT_EQ(row->attempts, 2);
  ASSERT_TRUE(row->error);
  EXPECT_NE(row->error->find("did not finish in 2 attempt(s)"), std::string::npos) << *row->error;
  EXPECT_NE(row->error->find("lease"), std::string::npos) << *row->error;
  EXPECT_TRUE(node_a->expireLapsedJobs(2).empty());
}

TEST_P(LeaseFixture, ALapsedJobWithACancelRequestEndsCancelled) {
  const auto job_id = addScan("A", 1).second;
  ASSERT_TRUE(node_a->claimNextJob(claimBy("a", 50)));
  EXPECT_EQ(node_b->requestCancel(job_id), JobChange::Done);
  std::this_thread::sleep_for(milliseconds(150));
  EXPECT_FALSE(node_b->claimNextJob(claimBy("b", 50)));
  const auto ended = node_b->expireLapsedJobs(3);
  ASSERT_EQ(ended.size(), 1U);
  EXPECT_EQ(ended[0].state, JobState::Cancelled);
  EXPECT_EQ(node_a->job(job_id)->error, "cancelled on request");
}

TEST_P(LeaseFixture, TheOldestTakeableJobGoesFirstAndAQueuedOneIsNotLeftBehind) {
  const auto first = addScan("A", 1).second;
  const auto second = addScan("B", 2).second;
  ASSERT_EQ(node_a->claimNextJob(claimBy("a", 50))->id, first);
  std::this_thread::sleep_for(milliseconds(150));
  // The lapsed job is older than the queued one.
  EXPECT_EQ(node_b->claimNextJob(claimBy("b", 10'000))->id, first);
  EXPECT_EQ(node_b->claimNextJob(claimBy("b", 10'000))->id, second);
  EXPECT_FALSE(node_a->claimNextJob(claimBy("a", 10'000)));
}

// PostgreSQL's NOTIFY wakes another node's idle workers: on an upload (the API node calls
// notifyJobQueued) and on a retry, which sends it at its commit.
TEST(JobListener, HearsQueuedAndRetriedJobsFromAnotherConnection) {
  testing::TempDir dir;
  const DataDir data{dir.path()};
  const testing::TestDatabase database{Backend::Postgres, data.databasePath()};
  const auto store = database.openStore();
  JobListener listener(database.url());
  EXPECT_FALSE(listener.wait(milliseconds(100)));
  store->notifyJobQueued();
  EXPECT_TRUE(listener.wait(milliseconds(5000)));
  EXPECT_FALSE(listener.wait(milliseconds(100)));  // heard once

  const NewScan scan{"T", "A", 1, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
  const Id job_id = testing::addScan(*store, SharedDirStore(dir.path()), scan).job_id;
  ASSERT_TRUE(store->claimNextJob());
  ASSERT_TRUE(store->failJob(job_id, "io.ply: truncated"));
  EXPECT_FALSE(listener.wait(milliseconds(100)));
  ASSERT_EQ(store->retryJob(job_id), JobChange::Done);
  EXPECT_TRUE(listener.wait(milliseconds(5000)));
}

INSTANTIATE_TEST_SUITE_P(Backends, LeaseFixture, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
