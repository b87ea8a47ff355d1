#include "server/workers/WorkerPool.h"

#include "storage/ScanFiles.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::server {
namespace {

struct WorkerFixture : ::testing::Test {
  testing::TempDir dir;
  std::shared_ptr<const storage::SharedDirStore> files =
      std::make_shared<const storage::SharedDirStore>(dir.path());
  storage::Store store{storage::DataDir(dir.path()).databasePath()};
  WorkerOptions options;

  storage::JobRow queueScan(const std::string& bytes) {
    storage::NewScan scan{"T", "S", 1, "mm", "ply", std::nullopt, 1, "00", std::nullopt};
    (void)testing::addScan(store, *files, scan, bytes);
    options.files = files;  // where the stored scans/<id>.ply is
    auto job = store.claimNextJob();
    EXPECT_TRUE(job);
    return *job;
  }
};

TEST_F(WorkerFixture, AnUnreadableScanFailsWithAReasonNamingTheScanNotThePath) {
  const auto job = queueScan("ply\nformat ascii 1.0\nelement vertex 5\nend_header\n1 2\n");
  service::runJob(store, job, options, [] { return true; });
  const auto done = store.job(job.id);
  EXPECT_EQ(done->state, storage::JobState::Failed);
  ASSERT_TRUE(done->error);
  EXPECT_NE(done->error->find("scan 1"), std::string::npos) << *done->error;
  EXPECT_EQ(done->error->find(dir.path().string()), std::string::npos) << *done->error;
  EXPECT_FALSE(store.analysis(job.scan_id));
}

// A metre file declared as mm: the job fails on the units, before any stage of the analysis.
TEST_F(WorkerFixture, AScanTooSmallForItsUnitsFailsNamingTheFix) {
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 400\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (int i = 0; i < 400; ++i) {
    ply += std::to_string(12.6 * (i % 20) / 19.0) + " " + std::to_string(8.4 * (i / 20) / 19.0) +
           " 6\n";
  }
  const auto job = queueScan(ply);
  service::runJob(store, job, options, [] { return true; });
  const auto done = store.job(job.id);
  EXPECT_EQ(done->state, storage::JobState::Failed);
  ASSERT_TRUE(done->error);
  EXPECT_EQ(done->error->rfind("units: read as millimetres, the scan is 12.6 mm across", 0), 0U)
      << *done->error;
  EXPECT_NE(done->error->find("upload it again with units=m"), std::string::npos) << *done->error;
}

TEST_F(WorkerFixture, ShutdownPutsTheJobBackInTheQueue) {
  const auto job = queueScan("ply\n");
  service::runJob(store, job, options, [] { return false; });
  EXPECT_EQ(store.job(job.id)->state, storage::JobState::Queued);
}

TEST_F(WorkerFixture, ACancelRequestStopsTheJobAtTheNextBoundary) {
  const auto job = queueScan("ply\n");
  ASSERT_EQ(store.requestCancel(job.id), storage::JobChange::Done);
  service::runJob(store, job, options, [] { return true; });
  EXPECT_EQ(store.job(job.id)->state, storage::JobState::Cancelled);
}

TEST_F(WorkerFixture, ThePoolDrainsTheQueueAndStops) {
  const auto job = queueScan("not a scan");
  store.requeueRunningJobs();
  options.workers = 2;
  WorkerPool pool(store, options);
  pool.start();
  pool.wake();
  for (int i = 0; i < 500 && store.job(job.id)->state != storage::JobState::Failed; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pool.stop();
  EXPECT_EQ(store.job(job.id)->state, storage::JobState::Failed);
}

// A node killed between a job's success and its automatic checks leaves the pair without
// one; the next pool's start makes it, once.
TEST_F(WorkerFixture, TheStartMakesTheAutomaticCheckACrashLeftUnmade) {
  options.files = files;
  options.workers = 1;
  for (const auto& [segment, order] : {std::pair{"A", 1}, std::pair{"B", 2}}) {
    const storage::NewScan scan{"T",          segment, order, "mm",        "ply",
                                std::nullopt, 1,       "00",  std::nullopt};
    const storage::ScanCreation created = testing::addScan(store, *files, scan, "ply\n");
    ASSERT_TRUE(store.claimNextJob());
    ASSERT_TRUE(store.completeJob(created.job_id, created.scan_id, "{}", true, true));
  }
  const auto checks = [&] { return store.checksPage({}, 0, 10); };
  ASSERT_TRUE(checks().empty()) << "both analysed, the crash came before the check";
  for (int start = 0; start < 2; ++start) {
    WorkerPool pool(store, options);
    pool.start();
    for (int i = 0; i < 500 && checks().empty(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pool.stop();
    const auto made = checks();
    ASSERT_EQ(made.size(), 1U) << "start " << start;
    EXPECT_TRUE(made[0].automatic);
  }
}

}  // namespace
}  // namespace towerscan::server
