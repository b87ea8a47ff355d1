// Webhooks over real HTTP: `towerscan serve` POSTs its events to a receiver on loopback (an
// httplib server in this test) that fails its first two deliveries. The retries keep the
// delivery id, every request is signed (recomputed here with OpenSSL), the events arrive in
// the order they happened, a restart between attempts still delivers, and a callback URL off
// the allow-list is refused.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <chrono>
#include <mutex>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
using Clock = std::chrono::system_clock;
const std::string kToken = "e2e-token-webhooks";
const std::string kSecret = "e2e-webhook-secret-0123456789";

struct Received {
  httplib::Headers headers;
  std::string body;
  int status = 0;  ///< what the receiver answered
  Clock::time_point at;
  [[nodiscard]] std::string header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

// A webhook receiver on 127.0.0.1 that answers 500 to its first `failures` requests.
class Receiver {
 public:
  explicit Receiver(int failures) : failures_(failures) {
    server_.Post("/hook", [this](const httplib::Request& req, httplib::Response& res) {
      std::lock_guard lock(mutex_);
      res.status = static_cast<int>(received_.size()) < failures_ ? 500 : 200;
      received_.push_back({req.headers, req.body, res.status, Clock::now()});
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~Receiver() {
    server_.stop();
    thread_.join();
  }
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  [[nodiscard]] std::string url() const {
    return "http://127.0.0.1:" + std::to_string(port_) + "/hook";
  }
  [[nodiscard]] std::vector<Received> received() {
    std::lock_guard lock(mutex_);
    return received_;
  }
  // Waits until `done(every request so far)` holds, two minutes at most; returns every request.
  template <typename Done>
  std::vector<Received> waitUntil(Done done) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
    while (std::chrono::steady_clock::now() < deadline) {
      const auto all = received();
      if (done(all)) return all;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return received();
  }
  // Waits until `accepted` requests were answered 200; returns every request.
  std::vector<Received> waitForAccepted(std::size_t accepted) {
    return waitUntil([accepted](const std::vector<Received>& all) {
      return static_cast<std::size_t>(std::count_if(all.begin(), all.end(), [](const Received& r) {
               return r.status == 200;
             })) >= accepted;
    });
  }

 private:
  int failures_;
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  std::mutex mutex_;
  std::vector<Received> received_;
};

std::string hmacHex(const std::string& key, const std::string& message) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
       reinterpret_cast<const unsigned char*>(message.data()), message.size(), digest, &length);
  std::string hex;
  char byte[3];
  for (unsigned int i = 0; i < length; ++i) {
    std::snprintf(byte, sizeof byte, "%02x", digest[i]);
    hex += byte;
  }
  return hex;
}

// What a receiver checks: the signature of timestamp "." body, and a fresh timestamp.
void expectSigned(const Received& r) {
  const std::string timestamp = r.header("X-Towerscan-Timestamp");
  ASSERT_FALSE(timestamp.empty());
  EXPECT_EQ(r.header("X-Towerscan-Signature"),
            "sha256=" + hmacHex(kSecret, timestamp + "." + r.body));
  const auto sent = Clock::time_point(std::chrono::seconds(std::stoll(timestamp)));
  EXPECT_LT(std::chrono::abs(r.at - sent), std::chrono::seconds(30));
  const json doc = json::parse(r.body);
  EXPECT_EQ(doc.at("id"), r.header("X-Towerscan-Delivery"));
  EXPECT_EQ(doc.at("type"), r.header("X-Towerscan-Event"));
  EXPECT_EQ(r.header("Content-Type"), "application/json");
}

// The tower.verdict_changed requests among `all`, in the order received.
std::vector<Received> verdictEvents(const std::vector<Received>& all) {
  std::vector<Received> events;
  std::copy_if(all.begin(), all.end(), std::back_inserter(events), [](const Received& r) {
    return r.header("X-Towerscan-Event") == "tower.verdict_changed";
  });
  return events;
}

std::filesystem::path webhookConfig(const TempDir& dir, const std::string& backoff_s) {
  const auto path = dir / "webhooks.conf";
  writeFile(path, "webhook_allow = 127.0.0.1\nwebhook_secret = " + kSecret +
                      "\nwebhook_backoff_s = " + backoff_s + "\nwebhook_max_backoff_s = 10\n");
  return path;
}

struct Webhooks : BackendTest {};

TEST_P(Webhooks, EventsAreSignedRetriedUnderOneIdAndDeliveredInOrder) {
  Receiver receiver(2);
  ServerProcess server(dir / "var", kToken,
                       {"--workers", "1", "--config", webhookConfig(dir, "0.3").string()});
  auto client = server.client();

  // Off the allow-list: another loopback address, another host, a scheme that is not http.
  auto refused = client.Put("/api/v1/towers/T1", R"({"callback_url": "http://127.0.0.2:9/hook"})",
                            "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 422) << refused->body;
  EXPECT_NE(json::parse(refused->body).value("detail", "").find("127.0.0.2:9"), std::string::npos);
  EXPECT_EQ(json::parse(refused->body).value("type", ""),
            "urn:towerscan:problem:callback-not-allowed");
  auto upload = client.Put("/api/v1/scans?tower=T1&segment=S1&units=mm&callback_url=" +
                               httplib::detail::encode_query_param("http://hooks.example/x"),
                           "0 0 0\n", "application/octet-stream");
  ASSERT_TRUE(upload);
  EXPECT_EQ(upload->status, 422) << upload->body;
  EXPECT_EQ(body(client.Get("/api/v1/towers"))["towers"].size(), 0u);  // nothing stored

  auto put = client.Put("/api/v1/towers/T1", json{{"callback_url", receiver.url()}}.dump(),
                        "application/json");
  ASSERT_TRUE(put);
  ASSERT_EQ(put->status, 200) << put->body;
  EXPECT_EQ(json::parse(put->body)["callback_url"], receiver.url());

  const SynthPair& pair = synthPair();
  const json upper = putScan(client, "tower=T1&segment=S13&order=13&units=mm", pair.upper_bytes);
  EXPECT_EQ(waitForJob(client, upper["job_id"].get<int>())["state"], "succeeded");
  const json lower = putScan(client, "tower=T1&segment=S14&order=14&units=mm", pair.lower_bytes);
  EXPECT_EQ(waitForJob(client, lower["job_id"].get<int>())["state"], "succeeded");

  const std::vector<Received> all = receiver.waitForAccepted(4);
  ASSERT_EQ(all.size(), 6u);
  for (const auto& r : all) expectSigned(r);
  // The first event failed twice and was retried under its id before anything else was sent.
  const std::string first = all[0].header("X-Towerscan-Delivery");
  EXPECT_EQ(all[1].header("X-Towerscan-Delivery"), first);
  EXPECT_EQ(all[2].header("X-Towerscan-Delivery"), first);
  EXPECT_EQ(all[0].body, all[2].body);  // the same bytes on every attempt
  EXPECT_EQ(all[2].status, 200);
  // Retried after a backoff (0.3 s at least half of it, then twice that).
  EXPECT_GE(all[1].at - all[0].at, std::chrono::milliseconds(140));
  EXPECT_GE(all[2].at - all[1].at, std::chrono::milliseconds(290));

  std::vector<json> events;
  for (std::size_t i = 2; i < all.size(); ++i) events.push_back(json::parse(all[i].body));
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0]["type"], "job.succeeded");
  EXPECT_EQ(events[0]["data"]["job_id"], upper["job_id"]);
  EXPECT_EQ(events[0]["data"]["scan_id"], upper["scan_id"]);
  EXPECT_EQ(events[0]["data"]["segment"], "S13");
  EXPECT_EQ(events[0]["data"]["tower"], "T1");
  EXPECT_EQ(events[0]["data"]["state"], "succeeded");
  EXPECT_EQ(events[1]["type"], "job.succeeded");
  EXPECT_EQ(events[1]["data"]["job_id"], lower["job_id"]);
  EXPECT_EQ(events[2]["type"], "check.created");
  EXPECT_EQ(events[2]["data"]["upper_scan"], upper["scan_id"]);
  EXPECT_EQ(events[2]["data"]["lower_scan"], lower["scan_id"]);
  EXPECT_EQ(events[2]["data"]["automatic"], true);
  EXPECT_EQ(events[3]["type"], "tower.verdict_changed");
  EXPECT_EQ(events[3]["data"]["tower"], "T1");
  EXPECT_TRUE(events[3]["data"]["previous"].is_null());
  const std::string verdict = events[3]["data"]["verdict"];
  EXPECT_TRUE(verdict == "pass" || verdict == "fail") << verdict;
  std::vector<std::string> ids;
  for (const auto& e : events) ids.push_back(e["id"]);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(std::unique(ids.begin(), ids.end()), ids.end());

  // The outbox as the API shows it, paged.
  const json page = body(client.Get("/api/v1/webhook-deliveries?limit=3"));
  ASSERT_EQ(page["webhook_deliveries"].size(), 3u);
  EXPECT_FALSE(page["links"]["next"].is_null());
  const json& head = page["webhook_deliveries"][0];
  EXPECT_EQ(head["id"], first);
  EXPECT_EQ(head["state"], "delivered");
  EXPECT_EQ(head["attempts"], 3);
  EXPECT_EQ(head["last_status"], 200);
  EXPECT_EQ(head["url"], receiver.url());
  const json rest = body(client.Get(page["links"]["next"].get<std::string>()));
  ASSERT_EQ(rest["webhook_deliveries"].size(), 1u);
  EXPECT_EQ(rest["webhook_deliveries"][0]["type"], "tower.verdict_changed");
  EXPECT_EQ(
      body(client.Get("/api/v1/webhook-deliveries?state=pending"))["webhook_deliveries"].size(),
      0u);
  EXPECT_EQ(client.Get("/api/v1/webhook-deliveries?state=lost")->status, 400);
}

TEST_P(Webhooks, ARestartBetweenAttemptsStillDelivers) {
  Receiver receiver(2);
  const auto config = webhookConfig(dir, "3");
  std::string delivery;
  {
    ServerProcess server(dir / "var", kToken, {"--workers", "1", "--config", config.string()});
    auto client = server.client();
    const std::string query = "tower=T2&segment=S13&order=13&units=mm&callback_url=" +
                              httplib::detail::encode_query_param(receiver.url());
    const json scan = putScan(client, query, synthPair().upper_bytes);
    EXPECT_EQ(waitForJob(client, scan["job_id"].get<int>())["state"], "succeeded");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (receiver.received().empty() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_EQ(receiver.received().size(), 1u);
    delivery = receiver.received()[0].header("X-Towerscan-Delivery");
    EXPECT_EQ(server.terminate(), 0);
  }
  const auto restarted = Clock::now();
  ServerProcess server(dir / "var", kToken, {"--workers", "1", "--config", config.string()});
  const std::vector<Received> all = receiver.waitForAccepted(1);
  ASSERT_EQ(all.size(), 3u);
  for (const auto& r : all) {
    expectSigned(r);
    EXPECT_EQ(r.header("X-Towerscan-Delivery"), delivery);
    EXPECT_EQ(r.header("X-Towerscan-Event"), "job.succeeded");
  }
  EXPECT_GT(all[2].at, restarted);  // sent by the new process, from the stored outbox
  auto client = server.client();
  // The receiver has answered; the server records that a moment later.
  json rows;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  do {
    rows = body(client.Get("/api/v1/webhook-deliveries?state=delivered"));
  } while (rows["webhook_deliveries"].empty() && std::chrono::steady_clock::now() < deadline);
  ASSERT_EQ(rows["webhook_deliveries"].size(), 1u);
  EXPECT_EQ(rows["webhook_deliveries"][0]["state"], "delivered");
  EXPECT_EQ(rows["webhook_deliveries"][0]["attempts"], 3);
}

// A tolerance change that flips the tower's erection verdict is delivered as an event; one that
// leaves the verdict as it was is none.
TEST_P(Webhooks, ATolerancesChangeThatFlipsTheVerdictIsDelivered) {
  const auto out = dir / "tower";
  ASSERT_EQ(runTowerscan("synth-tower " + out.string() +
                         " --segments 2 --points 400000 --seed 2 --threads 1")
                .exit_code,
            0);
  const json truth = json::parse(readFile(out / "truth.json"));
  Receiver receiver(0);
  ServerProcess server(dir / "var", kToken,
                       {"--workers", "1", "--config", webhookConfig(dir, "0.3").string()});
  auto client = server.client();
  auto put = client.Put("/api/v1/towers/T1", json{{"callback_url", receiver.url()}}.dump(),
                        "application/json");
  ASSERT_TRUE(put && put->status == 200) << (put ? put->body : "no answer");
  for (std::size_t k = 0; k < 2; ++k) {
    const json scan =
        putScan(client,
                "tower=T1&segment=S" + std::to_string(k + 1) + "&order=" + std::to_string(k + 1) +
                    "&units=mm&design_x=" + designX(truth["design_x"][k]),
                readFile(out / truth["segments"][k].get<std::string>()));
    ASSERT_EQ(waitForJob(client, scan["job_id"].get<int>())["state"], "succeeded");
  }
  // Under the default tolerances this tower passes (its corner steps are below 1 mm).
  const auto passes = [](const std::vector<Received>& all) {
    const std::vector<Received> events = verdictEvents(all);
    return !events.empty() && json::parse(events.back().body)["data"]["verdict"] == "pass";
  };
  const std::vector<Received> analysed = receiver.waitUntil(passes);
  ASSERT_TRUE(passes(analysed));
  ASSERT_TRUE(body(client.Get("/api/v1/towers/T1/erection"))["pass"].get<bool>());

  // Each PUT's verdict event is written with the verdict, before the answer.
  const auto verdictsInOutbox = [&] {
    const json outbox = body(client.Get("/api/v1/webhook-deliveries?limit=100"));
    const json& rows = outbox["webhook_deliveries"];
    return std::count_if(rows.begin(), rows.end(),
                         [](const json& row) { return row["type"] == "tower.verdict_changed"; });
  };
  struct Change {
    const char* tolerances;
    const char* previous;  // nullptr: the verdict stays, no event
    const char* verdict;
  };
  std::ptrdiff_t expected = std::ssize(verdictEvents(analysed));
  for (const Change& change : {Change{R"({"corner_step_mm": 0.1})", "pass", "fail"},
                               Change{R"({"corner_step_mm": 0.2})", nullptr, "fail"},
                               Change{R"({"corner_step_mm": null})", "fail", "pass"}}) {
    SCOPED_TRACE(change.tolerances);
    put = client.Put("/api/v1/towers/T1", change.tolerances, "application/json");
    ASSERT_TRUE(put && put->status == 200) << (put ? put->body : "no answer");
    EXPECT_EQ(body(client.Get("/api/v1/towers/T1/erection"))["pass"],
              std::string(change.verdict) == "pass");
    if (change.previous) ++expected;
    EXPECT_EQ(verdictsInOutbox(), expected);
    if (!change.previous) continue;
    const std::vector<Received> all = receiver.waitUntil([&](const std::vector<Received>& got) {
      return std::ssize(verdictEvents(got)) >= expected;
    });
    const std::vector<Received> events = verdictEvents(all);
    ASSERT_EQ(std::ssize(events), expected);
    expectSigned(events.back());
    const json event = json::parse(events.back().body);
    EXPECT_EQ(event["data"]["tower"], "T1");
    EXPECT_EQ(event["data"]["previous"], change.previous);
    EXPECT_EQ(event["data"]["verdict"], change.verdict);
    EXPECT_EQ(event["data"]["segments"], 2);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, Webhooks, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
