// Hostile requests against the real `towerscan serve`: each gets its expected status and
// the server stays up. Raw sockets send what httplib's client would correct. Names like
// ../../etc and '; DROP TABLE in tower and segment, invalid UTF-8 in the tower and a
// 5000-deep JSON array are in ServiceTest.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <csignal>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
const std::string kToken = "hostile-token-9d0e";
const std::string kAuth = "Authorization: Bearer " + kToken + "\r\n";

std::string rawPut(const std::string& target, const std::string& extra_headers,
                   const std::string& body) {
  return "PUT " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + kAuth + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

// `prefix` then `count` times `c` (gcc 12 warns falsely on "literal" + std::string(n, c)).
std::string padded(std::string prefix, std::size_t count, char c) {
  prefix.append(count, c);
  return prefix;
}

// The body of a raw response (after the blank line).
std::string rawBody(const std::string& response) {
  const auto at = response.find("\r\n\r\n");
  return at == std::string::npos ? std::string() : response.substr(at + 4);
}

struct HostileInputTest : BackendTest {
  void SetUp() override {
    BackendTest::SetUp();
    std::signal(SIGPIPE, SIG_IGN);
    server = std::make_unique<ServerProcess>(
        data, kToken,
        std::vector<std::string>{"--timeout-s", "1", "--upload-rate-grace-s", "1",
                                 "--min-upload-bytes-per-s", "100000", "--workers", "1"});
  }
  // Alive, answering, and nothing left half-written.
  void expectHealthy() {
    ASSERT_TRUE(server->alive()) << server->log();
    auto client = server->client();
    auto health = client.Get("/api/v1/towers");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
    EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
  }
  int status(const std::string& request, milliseconds timeout = milliseconds(10000)) {
    return rawStatus(rawRequest(server->port(), request, timeout));
  }

  std::unique_ptr<ServerProcess> server;
};

TEST_P(HostileInputTest, OversizedHeadersAreRefused) {
  const std::string get = "GET /api/v1/towers HTTP/1.1\r\nHost: x\r\n" + kAuth;
  // One header line longer than httplib's 8 KiB line limit.
  EXPECT_EQ(status(get + padded("X-Big: ", 100000, 'a') + "\r\n\r\n"), 400);
  // A request line (URI) of 100 KB.
  EXPECT_EQ(status(padded("GET /api/v1/towers?", 100000, 'a') + " HTTP/1.1\r\n" + kAuth + "\r\n"),
            414);
  // Many small headers, 1 MB in all.
  std::string many = get;
  for (int i = 0; i < 20000; ++i) many += "X-H" + std::to_string(i) + ": " + "v\r\n";
  const int many_status = status(many + "\r\n");
  EXPECT_EQ(many_status, 431);
  expectHealthy();
}

TEST_P(HostileInputTest, SlowDripBodiesAndStalledUploadsAreCutOff) {
  // Drips 10 bytes every 50 ms: below 100 kB/s once the 1 s grace is over: 408.
  {
    RawConnection drip(server->port());
    const std::string head = "PUT /api/v1/scans?tower=T&segment=S&units=mm HTTP/1.1\r\n" + kAuth +
                             "Content-Length: 1000000\r\n\r\n";
    ASSERT_TRUE(drip.send(head));
    std::string answer;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(8);
    while (std::chrono::steady_clock::now() < until) {
      if (!drip.send("1 2 3\n4 5 \n")) break;
      answer += drip.receive(milliseconds(50));
      if (!answer.empty()) break;
    }
    answer += drip.receive(milliseconds(1000));
    EXPECT_EQ(rawStatus(answer), 408) << answer;
    EXPECT_NE(rawBody(answer).find("too slow"), std::string::npos) << answer;
  }
  // Sends part of the body and stops: the 1 s read timeout ends it.
  {
    RawConnection stalled(server->port());
    const auto start = std::chrono::steady_clock::now();
    ASSERT_TRUE(
        stalled.send(rawPut("/api/v1/scans?tower=T&segment=S&units=mm", "", std::string(1000, '1'))
                         .substr(0, 300)));
    const std::string answer = stalled.receive(milliseconds(8000));
    const auto waited = std::chrono::steady_clock::now() - start;
    EXPECT_LT(waited, std::chrono::seconds(6)) << "the stalled upload held the connection";
    const int code = rawStatus(answer);
    EXPECT_TRUE(code == 0 || code == 400) << answer;  // closed, or told it was cut short
  }
  // Headers that never end.
  {
    RawConnection headers(server->port());
    ASSERT_TRUE(headers.send("GET /api/v1/towers HTTP/1.1\r\nHost: x\r\n"));
    const std::string answer = headers.receive(milliseconds(8000));
    EXPECT_EQ(rawStatus(answer) == 0 || rawStatus(answer) == 400, true) << answer;
  }
  expectHealthy();
}

TEST_P(HostileInputTest, HugeAndDeeplyNestedJsonIsRefused) {
  auto client = server->client();
  // 10 MB of JSON: over the 64 KiB limit.
  const std::string huge =
      padded(R"({"upper_scan": 1, "lower_scan": 2, "pad": ")", 10 << 20, 'x') + "\"}";
  auto big = client.Post("/api/v1/assembly-checks", huge, "application/json");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413) << big->body;
  EXPECT_EQ(big->get_header_value("Content-Type"), "application/problem+json");
  // Objects nested as deep as fits in 64 KiB, closed properly.
  std::string nested;
  for (int i = 0; i < 10000; ++i) nested += R"({"a":)";
  nested += padded("1", 10000, '}');
  auto deep = client.Post("/api/v1/assembly-checks", nested, "application/json");
  ASSERT_TRUE(deep);
  EXPECT_EQ(deep->status, 400) << deep->body;
  // Valid JSON of the wrong shape and types.
  for (const std::string& wrong : std::vector<std::string>{
           std::string(R"([1, 2])"), std::string(R"({"upper_scan": "1", "lower_scan": 2})"),
           std::string(R"({"upper_scan": 1e400, "lower_scan": 2})"),
           std::string(R"({"upper_scan": 1, "lower_scan": 2, "tolerance_mm": -1})"),
           std::string("{\"upper_scan\": 1, \"lower_scan\": 2, \"x\": \"\xff\"}")}) {
    auto res = client.Post("/api/v1/assembly-checks", wrong, "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << wrong << " -> " << res->body;
  }
  expectHealthy();
}

TEST_P(HostileInputTest, InvalidUtf8InNamesIsRefusedOrStoredSafely) {
  auto client = server->client();
  // Overlong '/', a lone surrogate, a stray continuation byte, a truncated sequence.
  for (const std::string& name :
       std::vector<std::string>{"%C0%AF", "%ED%A0%80", "%80abc", "abc%E2%82"}) {
    for (const std::string& field : std::vector<std::string>{"tower", "segment"}) {
      const std::string other = field == "tower" ? "segment=S" : "tower=T";
      auto res = client.Put("/api/v1/scans?" + field + "=" + name + "&" + other + "&units=mm",
                            "1 2 3\n", "text/plain");
      ASSERT_TRUE(res);
      EXPECT_EQ(res->status, 400) << field << "=" << name << " -> " << res->body;
    }
    auto segments = client.Get("/api/v1/towers/" + name + "/segments");
    ASSERT_TRUE(segments);
    EXPECT_TRUE(segments->status == 400 || segments->status == 404) << segments->body;
  }
  // A multipart file name is kept as original_name: invalid UTF-8 there must not break
  // the JSON answers.
  const httplib::MultipartFormDataItems items = {
      {"file", "1 2 3\n4 5 6\n", "bad\xff\xfe.xyz", "application/octet-stream"}};
  auto up = client.Post("/api/v1/scans?tower=T&segment=S&units=mm", items);
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 202) << up->body;
  const json accepted = json::parse(up->body);
  auto scan = client.Get(accepted["links"]["scan"].get<std::string>());
  ASSERT_TRUE(scan);
  EXPECT_EQ(scan->status, 200) << scan->body;
  EXPECT_TRUE(json::accept(scan->body)) << scan->body;
  auto segments = client.Get("/api/v1/towers/T/segments");
  ASSERT_TRUE(segments);
  EXPECT_EQ(segments->status, 200) << segments->body;
  expectHealthy();
}

TEST_P(HostileInputTest, PathTraversalInEveryStringParameterTouchesNoPath) {
  auto client = server->client();
  const std::string traversal = "..%2F..%2F..%2Fetc%2Fpasswd";
  // Query parameters that are not names: refused.
  for (const std::string& query : std::vector<std::string>{
           "tower=T&segment=S&units=" + traversal, "tower=T&segment=S&units=mm&format=" + traversal,
           "tower=T&segment=S&units=mm&order=" + traversal}) {
    auto res = client.Put("/api/v1/scans?" + query, "1 2 3\n", "text/plain");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << query << " -> " << res->body;
  }
  auto state = client.Get("/api/v1/jobs?state=" + traversal);
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 400);
  // Path parameters: ids must be numbers, the face upper or lower; raw dots are sent as is.
  for (const std::string& target : std::vector<std::string>{
           "/api/v1/scans/..%2F1", "/api/v1/scans/1/faces/..%2F..%2Fupper/contour",
           "/api/v1/towers/" + traversal + "/segments",
           "/api/v1/towers/" + traversal + "/assembly-checks", "/api/v1/jobs/..%2F1",
           "/api/v1/assembly-checks/..%2F..%2F1", "/api/v1/../../etc/passwd",
           "/../../etc/passwd"}) {
    const int code = status("GET " + target + " HTTP/1.1\r\nHost: x\r\n" + kAuth + "\r\n");
    EXPECT_TRUE(code == 400 || code == 404) << target << " -> " << code;
  }
  // A file name with ../ is kept as a name; the file is stored by id.
  const httplib::MultipartFormDataItems items = {
      {"file", "1 2 3\n4 5 6\n", "../../../escaped.xyz", "application/octet-stream"}};
  auto up = client.Post("/api/v1/scans?tower=T&segment=S&units=mm&order=1", items);
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 202) << up->body;
  const json scan = body(client.Get(json::parse(up->body)["links"]["scan"].get<std::string>()));
  EXPECT_EQ(scan["original_name"], "../../../escaped.xyz");
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename().string().find("escaped"), std::string::npos) << entry.path();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path().parent_path() / "escaped.xyz"));
  expectHealthy();
}

TEST_P(HostileInputTest, SqlMetacharactersInNamesAreJustNames) {
  auto client = server->client();
  const std::vector<std::pair<std::string, std::string>> names = {
      {"%25", "%"},
      {"_", "_"},
      {"%22%20OR%201%3D1%20--", "\" OR 1=1 --"},
      {"a%27%27b%3B", "a''b;"},
      {"%2A", "*"},
      {"x%5C%27", "x\\'"}};
  for (const auto& [encoded, name] : names) {
    auto res = client.Put("/api/v1/scans?tower=" + encoded + "&segment=" + encoded + "&units=mm",
                          "1 2 3\n", "text/plain");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 202) << name << " -> " << res->body;
  }
  const json towers = body(client.Get("/api/v1/towers"));
  ASSERT_EQ(towers["towers"].size(), names.size());
  for (const auto& [encoded, name] : names) {
    // Exact matches only: '%' and '_' are no wildcards.
    const json segments = body(client.Get("/api/v1/towers/" + encoded + "/segments"));
    EXPECT_EQ(segments["tower"], name);
    ASSERT_EQ(segments["segments"].size(), 1u) << name;
    EXPECT_EQ(segments["segments"][0]["name"], name);
  }
  auto unknown = client.Get("/api/v1/towers/%25%25/segments");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  // A NUL inside a name is refused, not truncated.
  auto nul = client.Put("/api/v1/scans?tower=a%00b&segment=S&units=mm", "1 2 3\n", "text/plain");
  ASSERT_TRUE(nul);
  EXPECT_EQ(nul->status, 400) << nul->body;
  expectHealthy();
}

TEST_P(HostileInputTest, MalformedTokensAreRefused) {
  const std::string get = "GET /api/v1/towers HTTP/1.1\r\nHost: x\r\n";
  for (const std::string& header : std::vector<std::string>{
           std::string("Authorization: Bearer\r\n"), std::string("Authorization: Bearer \r\n"),
           "Authorization: Bearer  " + kToken + "\r\n", "Authorization: Bearer " + kToken + "x\r\n",
           "Authorization: Bearer " + kToken.substr(0, kToken.size() - 1) + "\r\n",
           "Authorization: Bearer " + kToken + "\x01\r\n",
           padded("Authorization: Bearer ", 6000, 'a') + "\r\n",
           "Authorization: Bearer \xff\xfe\r\n", "Authorization: Token " + kToken + "\r\n",
           "Authorization: " + kToken + "\r\n", "X-Authorization: Bearer " + kToken + "\r\n"}) {
    const std::string answer = rawRequest(server->port(), get + header + "\r\n");
    EXPECT_EQ(rawStatus(answer), 401) << header;
    EXPECT_NE(answer.find("WWW-Authenticate: Bearer"), std::string::npos) << header;
  }
  // An upload with a bad token is refused before a byte is stored.
  const std::string upload =
      "PUT /api/v1/scans?tower=T&segment=S&units=mm HTTP/1.1\r\n"
      "Authorization: Bearer nope\r\nContent-Length: 6\r\n\r\n1 2 3\n";
  EXPECT_EQ(status(upload), 401);
  EXPECT_EQ(status(get + kAuth + "\r\n"), 200);
  expectHealthy();
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
}

TEST_P(HostileInputTest, UploadsThatLieAboutTheirContentLength) {
  const std::string target = "/api/v1/scans?tower=T&segment=S&units=mm";
  const std::string scan = "1 2 3\n4 5 6\n7 8 9\n";
  // Shorter than announced: the read times out (1 s) and nothing is kept.
  {
    RawConnection short_body(server->port());
    ASSERT_TRUE(short_body.send("PUT " + target + " HTTP/1.1\r\n" + kAuth +
                                "Content-Length: 100000\r\n\r\n" + scan));
    const std::string answer = short_body.receive(milliseconds(8000));
    const int code = rawStatus(answer);
    EXPECT_TRUE(code == 0 || code == 400) << answer;
  }
  // Longer than announced: the body is the announced bytes. The rest arrives with it and
  // httplib drops it; were it parsed as a next request, that would need its own token.
  {
    const std::string smuggled = "PUT " + target +
                                 "2 HTTP/1.1\r\nContent-Length: " + std::to_string(scan.size()) +
                                 "\r\n\r\n" + scan;
    RawConnection longer(server->port());
    ASSERT_TRUE(longer.send("PUT " + target + " HTTP/1.1\r\n" + kAuth + "Content-Length: " +
                            std::to_string(scan.size()) + "\r\n\r\n" + scan + smuggled));
    const std::string answer = longer.receive(milliseconds(1500), 2);
    EXPECT_EQ(rawStatus(answer), 202) << answer;
    if (const auto second = answer.find("HTTP/1.1", 5); second != std::string::npos) {
      EXPECT_EQ(rawStatus(answer.substr(second)), 401) << answer;
    }
  }
  // Content-Length values that are not a length, two differing ones, or one beside chunked.
  for (const std::string& framing : std::vector<std::string>{
           "Content-Length: abc\r\n", "Content-Length: -1\r\n", "Content-Length: 1e3\r\n",
           "Content-Length: 0x12\r\n", "Content-Length: 6\r\nContent-Length: 18\r\n",
           "Content-Length: 18\r\nTransfer-Encoding: chunked\r\n"}) {
    const std::string answer = rawRequest(
        server->port(), "PUT " + target + " HTTP/1.1\r\n" + kAuth + framing + "\r\n" + scan,
        milliseconds(4000));
    EXPECT_EQ(rawStatus(answer), 400) << framing << " -> " << answer;
  }
  const int huge = status("PUT " + target + " HTTP/1.1\r\n" + kAuth +
                              "Content-Length: 99999999999999999999999\r\n\r\n" + scan,
                          milliseconds(4000));
  EXPECT_EQ(huge, 413);
  expectHealthy();
  auto client = server->client();
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 1) << "only the honest upload is kept";
}

INSTANTIATE_TEST_SUITE_P(Backends, HostileInputTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
