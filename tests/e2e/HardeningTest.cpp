// Regressions of the attack on the real `towerscan serve` (issue 20): idempotency keys
// reused for another upload, no-token mode reached from another site, unauthenticated
// chunked bodies, transfer codings, checks that pair the wrong scans,
// Authorization header tricks and the small manners of refusals.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <memory>
#include <thread>
#include <vector>

namespace towerscan::testing {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
const std::string kToken = "harden-token-7e3a";
const std::string kAuth = "Authorization: Bearer " + kToken + "\r\n";

std::string flatScan(int seed) {
  std::string xyz;
  for (int i = 0; i < 2000; ++i) {
    xyz += std::to_string(i % 50 + seed) + " " + std::to_string(i / 50) + " 0\n";
  }
  return xyz;
}

std::string scansUrl(const std::string& query) {
  return "/api/v1/scans?" + query;
}

std::string detailOf(const httplib::Result& res) {
  if (!res) return "no answer";
  try {
    return json::parse(res->body).value("detail", "");
  } catch (const json::exception&) {
    return res->body;
  }
}

struct HardeningTest : BackendTest {
  void SetUp() override {
    BackendTest::SetUp();
    std::signal(SIGPIPE, SIG_IGN);
  }
};

TEST_P(HardeningTest, AReusedIdempotencyKeyWithAnotherBodyOrParametersIsRefused) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const httplib::Headers key = {{"Idempotency-Key", "site-7"}};
  auto first = client.Put(scansUrl("tower=T&segment=S&units=mm"), key, flatScan(0), "text/plain");
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 202) << first->body;

  auto other_file =
      client.Put(scansUrl("tower=T&segment=S&units=mm"), key, flatScan(1), "text/plain");
  ASSERT_TRUE(other_file);
  EXPECT_EQ(other_file->status, 422) << other_file->body;
  EXPECT_NE(detailOf(other_file).find("Idempotency-Key \"site-7\""), std::string::npos);
  EXPECT_NE(detailOf(other_file).find("SHA-256"), std::string::npos) << detailOf(other_file);

  auto other_segment =
      client.Put(scansUrl("tower=T&segment=S2&units=mm"), key, flatScan(0), "text/plain");
  ASSERT_TRUE(other_segment);
  EXPECT_EQ(other_segment->status, 422);
  EXPECT_NE(detailOf(other_segment).find("segment"), std::string::npos) << detailOf(other_segment);

  auto same = client.Put(scansUrl("tower=T&segment=S&units=mm"), key, flatScan(0), "text/plain");
  ASSERT_TRUE(same);
  EXPECT_EQ(same->status, 202);
  EXPECT_EQ(same->get_header_value("Idempotent-Replay"), "true");
  EXPECT_EQ(same->body, first->body);
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 1);
}

// The callback URL and design_x belong to the request a key names: another one, or none where
// the first had one, is refused with the problem named, by PUT and by a tus creation alike.
TEST_P(HardeningTest, AReusedIdempotencyKeyWithAnotherCallbackUrlIsRefused) {
  const auto config = dir / "webhooks.conf";
  writeFile(config, "webhook_allow = 127.0.0.1\nwebhook_secret = hardening-secret-0123456789\n");
  ServerProcess server(data, kToken, {"--workers", "1", "--config", config.string()});
  auto client = server.client();
  const httplib::Headers key = {{"Idempotency-Key", "hook-7"}};
  const auto upload = [&](const std::string& more) {
    return client.Put(scansUrl("tower=T&segment=S&units=mm" + more), key, flatScan(0),
                      "text/plain");
  };
  const auto callback = [](const std::string& url) {
    return "&callback_url=" + httplib::detail::encode_query_param(url);
  };
  const std::string hook = callback("http://127.0.0.1:9/a");
  auto first = upload(hook);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 202) << first->body;

  const auto expectRefused = [](const httplib::Result& res, const std::string& differs) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 422) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
    const json problem = json::parse(res->body);
    EXPECT_EQ(problem.value("type", ""), "urn:towerscan:problem:idempotency-key-reused");
    EXPECT_EQ(problem.value("detail", ""),
              "Idempotency-Key \"hook-7\" was first used for an upload with another " + differs +
                  "; a new upload needs a new key");
  };
  for (const auto& [more, differs] : {std::pair{callback("http://127.0.0.1:9/b"), "callback_url"},
                                      std::pair{std::string(), "callback_url"},
                                      std::pair{hook + "&design_x=1,0,0", "design_x"}}) {
    SCOPED_TRACE(more);
    expectRefused(upload(more), differs);
  }
  // A tus creation takes no callback_url: under this key it is another request too.
  expectRefused(client.Post("/api/v1/uploads",
                            {{"Idempotency-Key", "hook-7"},
                             {"Tus-Resumable", "1.0.0"},
                             {"Upload-Length", std::to_string(flatScan(0).size())},
                             {"Upload-Metadata", "tower VA==,segment Uw==,units bW0="}},
                            "", ""),
                "callback_url");

  auto same = upload(hook);
  ASSERT_TRUE(same);
  EXPECT_EQ(same->status, 202) << same->body;
  EXPECT_EQ(same->get_header_value("Idempotent-Replay"), "true");
  EXPECT_EQ(same->body, first->body);
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 1);
}

TEST_P(HardeningTest, ConcurrentUploadsUnderOneKeyStoreOneScanAndAllGetItsAnswer) {
  ServerProcess server(data, kToken, {"--workers", "1", "--max-concurrent-uploads", "16"});
  const httplib::Headers key = {{"Idempotency-Key", "race-1"}};
  constexpr int kUploads = 6;
  struct Answer {
    int status = 0;
    std::string body;
    bool replay = false;
  };
  std::vector<Answer> answers(kUploads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kUploads; ++i) {
    threads.emplace_back([&, i] {
      auto client = server.client();
      const auto res =
          client.Put(scansUrl("tower=T&segment=S&units=mm"), key, flatScan(0), "text/plain");
      if (res) {
        answers[static_cast<std::size_t>(i)] = {
            res->status, res->body, res->get_header_value("Idempotent-Replay") == "true"};
      }
    });
  }
  for (auto& thread : threads) thread.join();
  int replays = 0;
  for (const Answer& answer : answers) {
    EXPECT_EQ(answer.status, 202) << answer.body;
    EXPECT_EQ(answer.body, answers[0].body);
    if (answer.replay) ++replays;
  }
  EXPECT_EQ(replays, kUploads - 1);
  auto client = server.client();
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 1);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(data / "scans"),
                          std::filesystem::directory_iterator()),
            1);
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
}

TEST_P(HardeningTest, WithoutATokenOtherHostsAndOtherSitesPagesAreRefused) {
  ServerProcess server(data, "", {"--workers", "1"});
  const std::string port = std::to_string(server.port());
  const auto get = [&](const std::string& host) {
    return rawStatus(
        rawRequest(server.port(), "GET /api/v1/towers HTTP/1.1\r\nHost: " + host + "\r\n\r\n"));
  };
  EXPECT_EQ(get("127.0.0.1:" + port), 200);
  EXPECT_EQ(get("localhost:" + port), 200);
  EXPECT_EQ(get("[::1]:" + port), 200);
  EXPECT_EQ(get("127.0.0.2:" + port), 200);
  EXPECT_EQ(get("localhost"), 200);
  EXPECT_EQ(get("127.0.0.1.attacker.example:" + port), 403);
  EXPECT_EQ(get("[::1]:1"), 403);
  EXPECT_EQ(get("attacker.example:" + port), 403) << "DNS rebinding";
  EXPECT_EQ(get("127.0.0.1:1"), 403);

  auto client = server.client();
  const std::string url = scansUrl("tower=T&segment=S&units=mm");
  for (const auto& [name, value] : {std::pair{"Origin", std::string("http://attacker.example")},
                                    std::pair{"Origin", std::string("null")},
                                    std::pair{"Sec-Fetch-Site", std::string("cross-site")}}) {
    auto res = client.Put(url, {{name, value}}, flatScan(0), "text/plain");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403) << name << ": " << value;
  }
  // A CORS "simple" request cannot create a check: JSON bodies must say so.
  auto plain =
      client.Post("/api/v1/assembly-checks", R"({"upper_scan":1,"lower_scan":2})", "text/plain");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 415);
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 0) << "nothing was stored";

  // The dashboard's own upload: same origin.
  auto own =
      client.Put(url, {{"Origin", "http://127.0.0.1:" + port}, {"Sec-Fetch-Site", "same-origin"}},
                 flatScan(0), "text/plain");
  ASSERT_TRUE(own);
  EXPECT_EQ(own->status, 202) << own->body;
}

TEST_P(HardeningTest, AnUnauthenticatedChunkedBodyIsReadOnlyUpToTheDrainLimit) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  RawConnection connection(server.port());
  ASSERT_TRUE(
      connection.send("PUT /api/v1/scans?tower=T&segment=S&units=mm HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                      "Transfer-Encoding: chunked\r\n\r\n"));
  const std::string chunk_data(1 << 20, 'x');
  const std::string chunk = "100000\r\n" + chunk_data + "\r\n";
  std::uint64_t sent = 0;
  // 64 MiB are drained; the loop ends when the server stops reading (at most 256 MiB).
  while (sent < (std::uint64_t{256} << 20) && connection.send(chunk)) sent += chunk_data.size();
  EXPECT_LT(sent, std::uint64_t{100} << 20) << "the server read on past 64 MiB";
  EXPECT_TRUE(server.alive());
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
}

TEST_P(HardeningTest, AnUnknownTransferCodingIs501BeforeAnythingIsStored) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  const std::string answer =
      rawRequest(server.port(),
                 "PUT /api/v1/scans?tower=T&segment=S&units=mm HTTP/1.1\r\nHost: 127.0.0.1\r\n" +
                     kAuth + "Transfer-Encoding: gzip\r\n\r\n1 2 3\n",
                 milliseconds(5000));
  EXPECT_EQ(rawStatus(answer), 501) << answer;
  EXPECT_NE(answer.find("Connection: close"), std::string::npos) << answer;
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
}

TEST_P(HardeningTest, AuthorizationHeaderTricksAreRefused) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  const std::string get = "GET /api/v1/towers HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  const std::string with_nul =
      "Authorization: Bearer " + kToken + std::string(1, '\0') + "junk\r\n";
  const int nul = rawStatus(rawRequest(server.port(), get + with_nul + "\r\n"));
  EXPECT_TRUE(nul == 401 || nul == 400) << nul;
  EXPECT_EQ(rawStatus(rawRequest(server.port(), get + kAuth + kAuth + "\r\n")), 400);
  EXPECT_EQ(
      rawStatus(rawRequest(server.port(), get + "Authorization: bearer " + kToken + "\r\n\r\n")),
      200);
  EXPECT_EQ(
      rawStatus(rawRequest(server.port(), get + "Authorization: BEARER " + kToken + "\r\n\r\n")),
      200);
}

TEST_P(HardeningTest, ChecksPairingTheWrongScansAreRefusedAndCancelledScansFailTheirChecks) {
  ServerProcess server(data, kToken, {"--workers", "1"});
  auto client = server.client();
  const auto upload = [&](const std::string& where, int seed) {
    auto res = client.Put(scansUrl(where + "&units=mm"), flatScan(seed), "text/plain");
    EXPECT_TRUE(res && res->status == 202);
    return res ? json::parse(res->body) : json::object();
  };
  // Uploaded first and cancelled at once, queued or running: its job ends cancelled.
  const json doomed_scan = upload("tower=T1&segment=C&order=3", 3);
  auto cancel = client.Delete("/api/v1/jobs/" + std::to_string(doomed_scan["job_id"].get<int>()));
  ASSERT_TRUE(cancel);
  const std::int64_t a1 = upload("tower=T1&segment=A&order=1", 0)["scan_id"];
  const std::int64_t b2 = upload("tower=T2&segment=B&order=2", 1)["scan_id"];
  const std::int64_t a1_again = upload("tower=T1&segment=A&order=1", 2)["scan_id"];
  const auto check = [&](std::int64_t upper, std::int64_t lower) {
    return client.Post("/api/v1/assembly-checks",
                       json{{"upper_scan", upper}, {"lower_scan", lower}}.dump(),
                       "application/json");
  };
  auto towers = check(a1, b2);
  ASSERT_TRUE(towers);
  EXPECT_EQ(towers->status, 422);
  EXPECT_NE(detailOf(towers).find("one tower"), std::string::npos) << detailOf(towers);
  auto segment = check(a1, a1_again);
  ASSERT_TRUE(segment);
  EXPECT_EQ(segment->status, 422);
  EXPECT_NE(detailOf(segment).find("segment \"A\""), std::string::npos) << detailOf(segment);

  const std::int64_t c3 = doomed_scan["scan_id"];
  auto duplicate = client.Post("/api/v1/assembly-checks",
                               "{\"upper_scan\":" + std::to_string(a1) +
                                   ",\"lower_scan\":" + std::to_string(c3) +
                                   ",\"lower_scan\":" + std::to_string(a1) + "}",
                               "application/json");
  ASSERT_TRUE(duplicate);
  EXPECT_EQ(duplicate->status, 400);
  EXPECT_NE(detailOf(duplicate).find("lower_scan"), std::string::npos) << detailOf(duplicate);

  const json cancelled = waitForJob(client, doomed_scan["job_id"]);
  ASSERT_EQ(cancelled["state"], "cancelled") << cancelled.dump();
  auto doomed = check(c3, a1);  // scan c3 first: a1's flat scan fails its own analysis
  ASSERT_TRUE(doomed);
  EXPECT_EQ(doomed->status, 422) << doomed->body;
  EXPECT_NE(detailOf(doomed).find("cancelled"), std::string::npos) << detailOf(doomed);
}

TEST_P(HardeningTest, RefusalsCloseTheConnectionAndInvisibleNamesOrHugeTransformsAreRefused) {
  ServerProcess server(
      data, kToken,
      {"--workers", "1", "--upload-rate-grace-s", "1", "--min-upload-bytes-per-s", "100000000"});
  {
    // Closed after the answer, not kept alive for 5 s: asking for two answers returns at
    // the close.
    RawConnection malformed_connection(server.port());
    ASSERT_TRUE(malformed_connection.send("GET /\r\n\r\n"));
    const auto start = std::chrono::steady_clock::now();
    const std::string malformed = malformed_connection.receive(milliseconds(4000), 2);
    EXPECT_LT(std::chrono::steady_clock::now() - start, milliseconds(3000)) << "not closed";
    EXPECT_EQ(rawStatus(malformed), 400) << malformed;
    EXPECT_NE(malformed.find("Connection: close"), std::string::npos) << malformed;
  }

  // A drip-fed upload: 408, and the connection closes.
  RawConnection slow(server.port());
  ASSERT_TRUE(
      slow.send("PUT /api/v1/scans?tower=T&segment=S&units=mm HTTP/1.1\r\n"
                "Host: 127.0.0.1\r\n" +
                kAuth + "Content-Length: 1000000\r\n\r\n1 2 3\n"));
  std::string timed_out;
  for (int i = 0; i < 40 && rawStatus(timed_out) == 0; ++i) {
    if (!slow.send("4 5 6\n")) break;
    timed_out += slow.receive(milliseconds(100));
  }
  timed_out += slow.receive(milliseconds(2000));
  EXPECT_EQ(rawStatus(timed_out), 408) << timed_out;
  EXPECT_NE(timed_out.find("Connection: close"), std::string::npos) << timed_out;

  auto client = server.client();
  for (const std::string name : {"%20%20", "%E2%80%8B", "%E2%80%AE%E2%80%AC", "%EF%BB%BF%20"}) {
    auto res =
        client.Put(scansUrl("tower=" + name + "&segment=S&units=mm"), flatScan(0), "text/plain");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << name;
    EXPECT_NE(detailOf(res).find("visible"), std::string::npos) << detailOf(res);
  }

  httplib::MultipartFormDataItems parts = {
      {"file", flatScan(0), "a.xyz", "text/plain"},
      {"file", flatScan(1), "b.xyz", "text/plain"},
      {"transform_2", "[[1,0,0,1e308],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "", "application/json"}};
  auto huge = client.Post(scansUrl("tower=T&segment=S&units=m"), parts);
  ASSERT_TRUE(huge);
  EXPECT_EQ(huge->status, 422) << huge->body;
  EXPECT_NE(detailOf(huge).find("translation"), std::string::npos) << detailOf(huge);
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 0);
}

TEST_P(HardeningTest, SixteenDripFeedingClientsDoNotStarveHealthChecks) {
  ServerProcess server(data, kToken, {"--workers", "1", "--http-threads", "4"});
  std::vector<std::unique_ptr<RawConnection>> drips;
  for (int i = 0; i < 16; ++i) {
    drips.push_back(std::make_unique<RawConnection>(server.port()));
    ASSERT_TRUE(drips.back()->send("GET /api/v1/towers HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: "));
  }
  std::atomic<bool> done{false};
  // One header byte per client every 200 ms, for at most 10 s: each holds its connection.
  std::thread dripper([&] {
    for (int round = 0; round < 50 && !done; ++round) {
      for (auto& drip : drips) (void)drip->send("a");
      std::this_thread::sleep_for(milliseconds(200));
    }
  });
  std::this_thread::sleep_for(milliseconds(500));
  for (int i = 0; i < 5; ++i) {
    httplib::Client health("127.0.0.1", server.port());
    health.set_read_timeout(1, 0);
    health.set_connection_timeout(1, 0);
    const auto start = std::chrono::steady_clock::now();
    auto res = health.Get("/healthz");
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(res) << "no answer within 1 s while 16 clients drip";
    EXPECT_EQ(res->status, 200);
    EXPECT_LT(seconds, 1.0);
  }
  done = true;
  dripper.join();
}

INSTANTIATE_TEST_SUITE_P(Backends, HardeningTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
