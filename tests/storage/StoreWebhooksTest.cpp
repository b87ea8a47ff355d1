// The webhook outbox (storage/StoreWebhooks.cpp) on both backends: events are written by the
// state changes' own transactions, only where a callback URL is set; a verdict is an event only
// when it changes; and claims give each delivery to one node, in order per URL, with lapsed
// claims taken over.
#include "storage/Store.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace towerscan::storage {
namespace {

// Far enough ahead that every delivery is due.
constexpr const char* kLater = "9999-01-01T00:00:00.000Z";
constexpr const char* kLaterLease = "9999-01-01T00:01:00.000Z";
constexpr const char* kAfterLease = "9999-01-01T00:02:00.000Z";

struct StoreWebhooks : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  SharedDirStore data{dir.path()};
  testing::TestDatabase database{GetParam(), DataDir(dir.path()).databasePath()};
  std::unique_ptr<Store> node_a = database.openStore();
  std::unique_ptr<Store> node_b = database.openStore();
  Store& store = *node_a;

  ScanCreation addScan(const std::string& tower, const std::string& segment, std::int64_t order,
                       std::optional<std::string> url = std::nullopt) {
    NewScan scan{tower, segment, order, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
    scan.callback_url = std::move(url);
    return testing::addScan(store, data, scan);
  }

  std::vector<WebhookDeliveryRow> all() {
    return store.webhookDeliveriesPage(std::nullopt, 0, 500);
  }

  // The verdicts pass, fail, pass, … of `tower`, `count` changes.
  void flipVerdicts(const std::string& tower, int count) {
    for (int i = 0; i < count; ++i) {
      ASSERT_TRUE(store.setTowerVerdict(tower, i % 2 == 0 ? "pass" : "fail",
                                        [](const auto&) { return std::string("{}"); }));
    }
  }
};

TEST_P(StoreWebhooks, JobAndCheckEventsAreQueuedWithTheirChangeWhereAURLIsSet) {
  store.setTowerCallback("T", "http://hooks.test/tower");
  const ScanCreation lower = addScan("T", "S1", 1, "http://hooks.test/scan");
  const ScanCreation upper = addScan("T", "S2", 2);
  const ScanCreation elsewhere = addScan("U", "S1", 1);  // no URL anywhere: no event
  EXPECT_EQ(store.scan(lower.scan_id)->callback_url, "http://hooks.test/scan");
  EXPECT_EQ(store.scan(upper.scan_id)->callback_url, std::nullopt);
  store.completeJob(lower.job_id, lower.scan_id, "{}", true, true);
  store.failJob(upper.job_id, "no end face");
  store.failJob(elsewhere.job_id, "no end face");
  const Id check = store.createCheck(lower.scan_id, upper.scan_id, 5.0, true);

  const auto rows = all();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].type, "job.succeeded");
  EXPECT_EQ(rows[0].url, "http://hooks.test/scan");  // the scan's own URL first
  const auto job = nlohmann::json::parse(rows[0].data_json);
  EXPECT_EQ(job.at("job_id"), lower.job_id);
  EXPECT_EQ(job.at("scan_id"), lower.scan_id);
  EXPECT_EQ(job.at("tower"), "T");
  EXPECT_EQ(job.at("segment"), "S1");
  EXPECT_EQ(job.at("state"), "succeeded");
  EXPECT_TRUE(job.at("error").is_null());
  EXPECT_EQ(rows[1].type, "job.failed");
  EXPECT_EQ(rows[1].url, "http://hooks.test/tower");  // else the tower's
  EXPECT_EQ(nlohmann::json::parse(rows[1].data_json).at("error"), "no end face");
  EXPECT_EQ(rows[2].type, "check.created");
  const auto made = nlohmann::json::parse(rows[2].data_json);
  EXPECT_EQ(made.at("check_id"), check);
  EXPECT_EQ(made.at("upper_scan"), lower.scan_id);
  EXPECT_EQ(made.at("lower_segment"), "S2");
  EXPECT_EQ(made.at("automatic"), true);
  for (const auto& row : rows) {
    EXPECT_EQ(row.state, DeliveryState::Pending);
    EXPECT_EQ(row.attempts, 0);
    EXPECT_EQ(row.tower, "T");
    EXPECT_EQ(row.delivery_id.size(), 32u);
  }
  EXPECT_NE(rows[0].delivery_id, rows[1].delivery_id);
  // Without the tower's URL, a check goes to a scan's; without any, nothing is queued.
  store.setTowerCallback("T", std::nullopt);
  EXPECT_EQ(store.towerCallback("T"), std::nullopt);
  (void)store.createCheck(upper.scan_id, lower.scan_id, 5.0, false);
  ASSERT_EQ(all().size(), 4u);
  EXPECT_EQ(all()[3].url, "http://hooks.test/scan");
  const ScanCreation bare = addScan("T", "S3", 3);
  (void)store.createCheck(bare.scan_id, upper.scan_id, 5.0, false);
  EXPECT_EQ(all().size(), 4u);
}

TEST_P(StoreWebhooks, AVerdictIsAnEventOnlyWhenItChanges) {
  store.setTowerCallback("T", "http://hooks.test/t");
  std::vector<std::optional<std::string>> previous;
  const auto make = [&](const std::optional<std::string>& p) {
    previous.push_back(p);
    return std::string(R"({"n":1})");
  };
  EXPECT_TRUE(store.setTowerVerdict("T", "fail", make));
  EXPECT_FALSE(store.setTowerVerdict("T", "fail", make));
  EXPECT_TRUE(store.setTowerVerdict("T", "pass", make));
  EXPECT_FALSE(store.setTowerVerdict("nowhere", "pass", make));
  ASSERT_EQ(previous.size(), 2u);
  EXPECT_EQ(previous[0], std::nullopt);
  EXPECT_EQ(previous[1], "fail");
  const auto rows = all();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].type, "tower.verdict_changed");
  EXPECT_EQ(rows[1].data_json, R"({"n":1})");
}

TEST_P(StoreWebhooks, ClaimsGoInOrderPerURLAndALapsedClaimIsTakenOver) {
  store.setTowerCallback("A", "http://hooks.test/a");
  store.setTowerCallback("B", "http://hooks.test/b");
  flipVerdicts("A", 2);
  flipVerdicts("B", 1);
  // Not due before they were written.
  EXPECT_FALSE(store.claimWebhookDelivery("2000-01-01T00:00:00.000Z", kLaterLease));
  const auto a1 = store.claimWebhookDelivery(kLater, kLaterLease);
  ASSERT_TRUE(a1);
  EXPECT_EQ(a1->url, "http://hooks.test/a");
  EXPECT_EQ(a1->attempts, 1);
  EXPECT_EQ(a1->state, DeliveryState::Delivering);
  // A's second event waits for its first; B's goes ahead.
  const auto b1 = node_b->claimWebhookDelivery(kLater, kLaterLease);
  ASSERT_TRUE(b1);
  EXPECT_EQ(b1->url, "http://hooks.test/b");
  EXPECT_FALSE(node_b->claimWebhookDelivery(kLater, kLaterLease));
  EXPECT_TRUE(node_b->finishWebhookDelivery(*b1, {DeliveryState::Delivered, "", 204, {}}));
  // a1's node went silent: after its lease another node takes it, as a second attempt, and
  // the first node's late outcome is not recorded.
  const auto again = node_b->claimWebhookDelivery(kAfterLease, "9999-01-01T00:03:00.000Z");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->delivery_id, a1->delivery_id);
  EXPECT_EQ(again->attempts, 2);
  EXPECT_FALSE(store.finishWebhookDelivery(*a1, {DeliveryState::Delivered, "", 200, {}}));
  // A failed attempt goes back to pending with its schedule and error.
  EXPECT_TRUE(node_b->finishWebhookDelivery(
      *again, {DeliveryState::Pending, "9999-06-01T00:00:00.000Z", 503, "answered HTTP 503"}));
  EXPECT_FALSE(store.claimWebhookDelivery(kAfterLease, "9999-01-01T00:03:00.000Z"));
  const auto pending = store.webhookDeliveriesPage(DeliveryState::Pending, 0, 10);
  ASSERT_EQ(pending.size(), 2u);
  EXPECT_EQ(pending[0].delivery_id, a1->delivery_id);
  EXPECT_EQ(pending[0].last_status, 503);
  EXPECT_EQ(pending[0].last_error, "answered HTTP 503");
  EXPECT_EQ(pending[0].next_attempt_at, "9999-06-01T00:00:00.000Z");
  const auto third =
      store.claimWebhookDelivery("9999-06-01T00:00:00.000Z", "9999-06-01T00:01:00.000Z");
  ASSERT_TRUE(third);
  EXPECT_EQ(third->attempts, 3);
  EXPECT_TRUE(store.finishWebhookDelivery(*third, {DeliveryState::Failed, "", 500, "gave up"}));
  EXPECT_TRUE(store.webhookDeliveriesPage(DeliveryState::Failed, 0, 10).at(0).finished_at);
  // With its head failed for good, A's second event is next.
  const auto a2 =
      store.claimWebhookDelivery("9999-06-01T00:00:00.000Z", "9999-06-01T00:01:00.000Z");
  ASSERT_TRUE(a2);
  EXPECT_EQ(a2->url, "http://hooks.test/a");
  EXPECT_GT(a2->id, a1->id);
}

TEST_P(StoreWebhooks, TwoNodesClaimEachDeliveryOnceAndEachURLInOrder) {
  constexpr int kTowers = 3;
  constexpr int kEvents = 5;
  for (int t = 0; t < kTowers; ++t) {
    const std::string tower(1, static_cast<char>('A' + t));
    store.setTowerCallback(tower, "http://hooks.test/" + tower);
    flipVerdicts(tower, kEvents);
  }
  std::mutex mutex;
  std::map<std::string, std::vector<Id>> order;  // url → ids, as claimed
  std::vector<std::string> ids;
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    Store& node = i % 2 == 0 ? *node_a : *node_b;
    threads.emplace_back([&] {
      for (int idle = 0; idle < 200;) {
        const auto claimed = node.claimWebhookDelivery(kLater, kLaterLease);
        if (!claimed) {
          ++idle;
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          continue;
        }
        {
          std::lock_guard lock(mutex);
          order[claimed->url].push_back(claimed->id);
          ids.push_back(claimed->delivery_id);
        }
        EXPECT_TRUE(node.finishWebhookDelivery(*claimed, {DeliveryState::Delivered, "", 204, {}}));
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kTowers * kEvents));
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(std::unique(ids.begin(), ids.end()), ids.end());
  for (const auto& [url, claimed] : order) {
    EXPECT_EQ(claimed.size(), static_cast<std::size_t>(kEvents)) << url;
    EXPECT_TRUE(std::is_sorted(claimed.begin(), claimed.end())) << url;
  }
  EXPECT_EQ(store.webhookDeliveriesPage(DeliveryState::Delivered, 0, 100).size(),
            static_cast<std::size_t>(kTowers * kEvents));
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreWebhooks, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
