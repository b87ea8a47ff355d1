// The filtered, cursor-paged listings (storage/StoreListings.cpp) on both backends: every
// filter narrows, a check without a report matches neither within_tolerance value, and a
// cursor continues after the last id of its page.
#include "storage/Store.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace towerscan::storage {
namespace {

struct StoreListings : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  SharedDirStore data{dir.path()};
  testing::TestDatabase database{GetParam(), DataDir(dir.path()).databasePath()};
  std::unique_ptr<Store> opened = database.openStore();
  Store& store = *opened;

  Id addScan(const std::string& tower, const std::string& segment, std::int64_t order) {
    NewScan scan{tower, segment, order, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
    return testing::addScan(store, data, scan).scan_id;
  }
};

template <typename Row>
std::vector<Id> idsOf(const std::vector<Row>& rows) {
  std::vector<Id> ids;
  for (const Row& r : rows) ids.push_back(r.id);
  return ids;
}

TEST_P(StoreListings, ScanFiltersNarrowAndTheCursorContinues) {
  const Id a1 = addScan("A", "S1", 1);
  const Id a2 = addScan("A", "S2", 2);
  const Id a1_again = addScan("A", "S1", 1);  // replaces a1 as S1's current scan
  const Id b1 = addScan("B", "S1", 1);
  EXPECT_EQ(idsOf(store.scansPage({}, 0, 50)), (std::vector<Id>{a1, a2, a1_again, b1}));
  EXPECT_EQ(idsOf(store.scansPage({"A", std::nullopt, std::nullopt, std::nullopt}, 0, 50)),
            (std::vector<Id>{a1, a2, a1_again}));
  EXPECT_EQ(idsOf(store.scansPage({std::nullopt, "S1", std::nullopt, std::nullopt}, 0, 50)),
            (std::vector<Id>{a1, a1_again, b1}));
  EXPECT_EQ(idsOf(store.scansPage({"A", std::nullopt, std::nullopt, true}, 0, 50)),
            (std::vector<Id>{a2, a1_again}));
  EXPECT_EQ(idsOf(store.scansPage({std::nullopt, std::nullopt, std::nullopt, false}, 0, 50)),
            (std::vector<Id>{a1}));
  EXPECT_EQ(
      idsOf(store.scansPage({std::nullopt, std::nullopt, JobState::Queued, std::nullopt}, 0, 50))
          .size(),
      4u);
  EXPECT_TRUE(
      store.scansPage({std::nullopt, std::nullopt, JobState::Succeeded, std::nullopt}, 0, 50)
          .empty());
  // Two a page: the second starts after the first's last id.
  const auto first = store.scansPage({}, 0, 2);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(idsOf(store.scansPage({}, first.back().id, 2)), (std::vector<Id>{a1_again, b1}));
}

TEST_P(StoreListings, JobFiltersAndCounts) {
  const Id a = addScan("A", "S1", 1);
  addScan("A", "S2", 2);
  const auto all = store.jobsPage(std::nullopt, std::nullopt, 0, 50);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(store.countJobs(std::nullopt, std::nullopt), 2);
  EXPECT_EQ(store.countJobs(JobState::Queued, a), 1);
  EXPECT_EQ(store.countJobs(JobState::Running, std::nullopt), 0);
  const auto of_a = store.jobsPage(std::nullopt, a, 0, 50);
  ASSERT_EQ(of_a.size(), 1u);
  EXPECT_EQ(of_a[0].scan_id, a);
  EXPECT_EQ(idsOf(store.jobsPage(JobState::Queued, std::nullopt, all[0].id, 50)),
            (std::vector<Id>{all[1].id}));
}

TEST_P(StoreListings, CheckFiltersIncludingTheReportsVerdict) {
  const Id a1 = addScan("A", "S1", 1);
  const Id a2 = addScan("A", "S2", 2);
  const Id b1 = addScan("B", "S1", 1);
  const Id b2 = addScan("B", "S2", 2);
  const Id within = store.createCheck(a1, a2, 10.0, false);
  const Id out = store.createCheck(b1, b2, 10.0, false);
  const Id pending = store.createCheck(a2, a1, 10.0, false);
  store.finishCheck(within, R"({"within_tolerance": true, "max_error_mm": 2})");
  store.finishCheck(out, R"({"within_tolerance": false, "max_error_mm": 20})");
  const auto filtered = [&](CheckFilter f) { return idsOf(store.checksPage(f, 0, 50)); };
  EXPECT_EQ(filtered({}), (std::vector<Id>{within, out, pending}));
  CheckFilter f;
  f.within_tolerance = true;
  EXPECT_EQ(filtered(f), (std::vector<Id>{within}));
  f.within_tolerance = false;
  EXPECT_EQ(filtered(f), (std::vector<Id>{out}));  // the pending check has no verdict
  f = {};
  f.tower = "B";
  EXPECT_EQ(filtered(f), (std::vector<Id>{out}));
  f = {};
  f.scan_id = a1;
  EXPECT_EQ(filtered(f), (std::vector<Id>{within, pending}));
  f = {};
  f.segment = "S2";
  EXPECT_EQ(filtered(f).size(), 3u);
  f = {};
  f.state = CheckState::Pending;
  EXPECT_EQ(filtered(f), (std::vector<Id>{pending}));
  // A new scan of B's S2 leaves B's check behind.
  addScan("B", "S2", 2);
  f = {};
  f.current = false;
  EXPECT_EQ(filtered(f), (std::vector<Id>{out}));
  f.current = true;
  EXPECT_EQ(filtered(f), (std::vector<Id>{within, pending}));
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreListings, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
