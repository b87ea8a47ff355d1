// service/Webhooks: the signature against `openssl dgst -hmac`, the retry schedule, the
// allow-list's matching and its refusals, and the delivered document.
#include "service/Webhooks.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace towerscan::service {
namespace {

TEST(WebhookSignature, IsTheHmacSha256OfTimestampDotBody) {
  // printf '%s' '1766400000.{"id":"abc"}' | openssl dgst -sha256 -hmac 'a-secret-of-16-chars'
  EXPECT_EQ(webhookSignature("a-secret-of-16-chars", "1766400000", R"({"id":"abc"})"),
            "sha256=b78e1f6f0b58508654888e61d6ca26a89b8aed37adb50154a0e6d911d9fc1ba6");
  // The timestamp is signed: the same body at another time has another signature.
  EXPECT_NE(webhookSignature("a-secret-of-16-chars", "1766400001", R"({"id":"abc"})"),
            webhookSignature("a-secret-of-16-chars", "1766400000", R"({"id":"abc"})"));
  EXPECT_NE(webhookSignature("another-secret-16", "1766400000", R"({"id":"abc"})"),
            webhookSignature("a-secret-of-16-chars", "1766400000", R"({"id":"abc"})"));
}

TEST(WebhookBackoff, DoublesFromTheBaseUpToTheCapWithJitterInTheUpperHalf) {
  // Without jitter's share (jitter 1): 10, 20, 40, … capped at 300.
  EXPECT_DOUBLE_EQ(backoffSeconds(1, 10, 300, 1.0), 10.0);
  EXPECT_DOUBLE_EQ(backoffSeconds(2, 10, 300, 1.0), 20.0);
  EXPECT_DOUBLE_EQ(backoffSeconds(3, 10, 300, 1.0), 40.0);
  EXPECT_DOUBLE_EQ(backoffSeconds(6, 10, 300, 1.0), 300.0);
  EXPECT_DOUBLE_EQ(backoffSeconds(500, 10, 300, 1.0), 300.0);
  // Jitter 0 halves the delay; never below half, never above the full one.
  EXPECT_DOUBLE_EQ(backoffSeconds(3, 10, 300, 0.0), 20.0);
  EXPECT_DOUBLE_EQ(backoffSeconds(3, 10, 300, 0.5), 30.0);
  EXPECT_DOUBLE_EQ(backoffSeconds(3, 10, 300, 7.0), 40.0);
}

TEST(WebhookAllowList, AdmitsListedHostsPortsAndPrefixesOnly) {
  const std::vector<std::string> allow = {"hooks.example", "127.0.0.1:9000",
                                          "https://ci.example/towerscan"};
  EXPECT_EQ(callbackProblem("http://hooks.example/a?b=1", allow), "");
  EXPECT_EQ(callbackProblem("https://HOOKS.example:8443/", allow), "");
  EXPECT_EQ(callbackProblem("http://127.0.0.1:9000/hook", allow), "");
  EXPECT_EQ(callbackProblem("https://ci.example/towerscan/run/7", allow), "");
  EXPECT_EQ(callbackProblem("https://ci.example/towerscan", allow), "");
  // Another port, host, or a prefix continued past its boundary.
  EXPECT_NE(callbackProblem("http://127.0.0.1:9001/hook", allow).find("127.0.0.1:9001"),
            std::string::npos);
  EXPECT_NE(callbackProblem("http://hooks.example.evil.test/", allow), "");
  EXPECT_NE(callbackProblem("https://ci.example/towerscanner", allow), "");
  EXPECT_NE(callbackProblem("http://ci.example/towerscan", allow), "");
  // Not http(s), user info (which could hide the host), a fragment, spaces.
  EXPECT_NE(callbackProblem("ftp://hooks.example/", allow).find("http"), std::string::npos);
  EXPECT_NE(callbackProblem("http://hooks.example@evil.test/", allow).find("user info"),
            std::string::npos);
  EXPECT_NE(callbackProblem("http://hooks.example/#x", allow).find("fragment"), std::string::npos);
  EXPECT_NE(callbackProblem("http://hooks.example/a b", allow), "");
  EXPECT_NE(callbackProblem("http://hooks.example:99999/", allow), "");
  // Without a list, webhooks are off.
  EXPECT_NE(callbackProblem("http://hooks.example/", {}).find("off"), std::string::npos);
}

TEST(WebhookAllowList, ParsesTheTargetAndDefaultPorts) {
  std::string problem;
  const auto plain = parseCallbackUrl("http://Hooks.Example?x=1", problem);
  ASSERT_TRUE(plain) << problem;
  EXPECT_EQ(plain->host, "hooks.example");
  EXPECT_EQ(plain->port, 80);
  EXPECT_EQ(plain->target, "/?x=1");
  const auto v6 = parseCallbackUrl("https://[::1]/h", problem);
  ASSERT_TRUE(v6) << problem;
  EXPECT_EQ(v6->host, "::1");
  EXPECT_EQ(v6->port, 443);
  EXPECT_EQ(v6->target, "/h");
}

TEST(WebhookBody, CarriesTheEnvelopeAndTheStoredDataInOrder) {
  storage::WebhookDeliveryRow row;
  row.delivery_id = "d1";
  row.type = "job.succeeded";
  row.created_at = "2026-12-22T06:11:10.123Z";
  row.data_json = R"({"job_id":3,"scan_id":2})";
  EXPECT_EQ(webhookBody(row),
            R"({"id":"d1","type":"job.succeeded","created_at":"2026-12-22T06:11:10.123Z",)"
            R"("data":{"job_id":3,"scan_id":2}})");
}

TEST(WebhookTimes, RoundTripTheDatabasesFormat) {
  const auto time = parseUtcText("2026-12-22T06:11:10.123Z");
  ASSERT_TRUE(time);
  EXPECT_EQ(utcText(*time), "2026-12-22T06:11:10.123Z");
  EXPECT_EQ(utcText(*time + std::chrono::milliseconds(900)), "2026-12-22T06:11:11.023Z");
  EXPECT_FALSE(parseUtcText("2026-12-22 06:11:10"));
}

}  // namespace
}  // namespace towerscan::service
