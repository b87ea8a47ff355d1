// Two Stores on one database (two server processes, or two nodes on PostgreSQL) racing on
// the queue and the automatic checks.
#include "storage/Store.h"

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

}  // namespace
}  // namespace towerscan::storage
