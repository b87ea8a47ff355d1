#include "api/ScanJson.h"

#include <gtest/gtest.h>

namespace towerscan::api {
namespace {

TEST(ScanJsonTest, AJobThatHasNotBegunAStageIsInStageQueued) {
  storage::JobRow job;
  job.id = 3;
  job.scan_id = 2;
  job.stage = "";  // as stored when queued or requeued
  EXPECT_EQ(jobJson(job)["stage"], "queued");
  job.state = storage::JobState::Running;
  job.stage = "faces";
  EXPECT_EQ(jobJson(job)["stage"], "faces");
}

}  // namespace
}  // namespace towerscan::api
