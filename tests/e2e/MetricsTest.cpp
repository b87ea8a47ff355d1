// End-to-end: GET /metrics and the JSON request log of the real `towerscan serve`.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "metrics-token-41c2";

// The value of the sample `name{labels}` exactly as rendered (labels in the server's order),
// or -1 when there is none.
double sampleValue(const std::string& text, const std::string& series) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.size() > series.size() && line.compare(0, series.size(), series) == 0 &&
        line[series.size()] == ' ') {
      return std::stod(line.substr(series.size() + 1));
    }
  }
  return -1.0;
}

struct MetricsE2eTest : BackendTest {};

TEST_P(MetricsE2eTest, AfterAnUploadAndAFinishedJobMetricsAndJsonLogsShowThem) {
  const std::string synth = towerscanBinary().string() + " synth " + (dir / "pair").string() +
                            " --points 200000 --seed 1 >/dev/null 2>&1";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  const std::string scan = readFile(dir / "pair" / "upper.ply");

  ServerProcess server(dir / "data", kToken, {"--log-format", "json"});
  auto client = server.client();

  // Behind the token like every route but the health checks.
  auto anonymous = server.anonymousClient().Get("/metrics");
  ASSERT_TRUE(anonymous);
  EXPECT_EQ(anonymous->status, 401);

  auto up = client.Put("/api/v1/scans?tower=T1&segment=S13&order=13&units=mm", scan,
                       "application/octet-stream");
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 202) << up->body;
  const std::string upload_id = up->get_header_value("X-Request-Id");
  const json job = waitForJob(client, json::parse(up->body).at("job_id").get<std::int64_t>());
  ASSERT_EQ(job.value("state", ""), "succeeded") << job.dump();
  auto missing = client.Get("/no/such/thing");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);

  // The logger counts a request after its answer went out, and each request here is a new
  // connection on another server thread: wait until the 404 just answered is counted. The
  // stage timings reach the server over the analysis process's pipe, read by a worker at
  // nice 10: under load they may land just after the job shows succeeded.
  const std::string not_found_key =
      "towerscan_http_requests_total{method=\"GET\",route=\"other\",status=\"404\"}";
  const std::string faces_key = "towerscan_stage_duration_seconds_count{stage=\"faces\"}";
  auto res = client.Get("/metrics");
  for (int attempt = 0;; ++attempt) {
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    if ((sampleValue(res->body, not_found_key) >= 1.0 && sampleValue(res->body, faces_key) > 0.0) ||
        attempt == 50) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    res = client.Get("/metrics");
  }
  EXPECT_EQ(res->get_header_value("Content-Type").rfind("text/plain; version=0.0.4", 0), 0U);
  const std::string& text = res->body;
  EXPECT_EQ(sampleValue(text, "towerscan_upload_bytes_total"), static_cast<double>(scan.size()));
  EXPECT_EQ(sampleValue(text, "towerscan_jobs{state=\"succeeded\"}"), 1.0);
  EXPECT_EQ(sampleValue(text, "towerscan_jobs{state=\"queued\"}"), 0.0);
  EXPECT_EQ(sampleValue(text, "towerscan_queue_length"), 0.0);
  for (const std::string stage : {"read", "preprocess", "faces"}) {
    EXPECT_GT(sampleValue(text, "towerscan_stage_duration_seconds_count{stage=\"" + stage + "\"}"),
              0.0)
        << stage << "\n"
        << text;
  }
  EXPECT_GT(
      sampleValue(text, "towerscan_stage_duration_seconds_bucket{stage=\"faces\",le=\"+Inf\"}"),
      0.0);
  EXPECT_EQ(sampleValue(text,
                        "towerscan_http_requests_total{method=\"PUT\",route=\"/api/v1/"
                        "scans\",status=\"202\"}"),
            1.0);
  EXPECT_GE(sampleValue(text,
                        "towerscan_http_requests_total{method=\"GET\",route=\"/api/v1/jobs/"
                        "{id}\",status=\"200\"}"),
            1.0);
  EXPECT_EQ(sampleValue(text,
                        "towerscan_http_requests_total{method=\"GET\",route=\"/"
                        "metrics\",status=\"401\"}"),
            1.0);
  EXPECT_EQ(sampleValue(text, not_found_key), 1.0);
  // No raw path becomes a label.
  EXPECT_EQ(text.find("/api/v1/jobs/1\""), std::string::npos);
  EXPECT_GT(sampleValue(text, "process_resident_memory_bytes"), 0.0);

  EXPECT_EQ(server.terminate(), 0);
  std::istringstream log(server.log());
  std::string line;
  int lines = 0;
  bool saw_upload = false;
  std::set<std::string> paths;
  while (std::getline(log, line)) {
    ++lines;
    const json entry = json::parse(line, nullptr, false);
    ASSERT_TRUE(entry.is_object()) << "not a JSON object: " << line;
    EXPECT_TRUE(entry.contains("time") && entry.contains("level") && entry.contains("msg")) << line;
    if (entry.value("msg", "") != "request") continue;
    for (const char* field : {"id", "method", "path", "status", "bytes_in", "bytes_out", "ms"}) {
      EXPECT_TRUE(entry.contains(field)) << field << " missing in " << line;
    }
    EXPECT_TRUE(entry.at("status").is_number_integer()) << line;
    EXPECT_TRUE(entry.at("ms").is_number()) << line;
    paths.insert(entry.value("path", ""));
    if (entry.value("id", "") == upload_id) {
      saw_upload = true;
      EXPECT_EQ(entry.value("method", ""), "PUT");
      EXPECT_EQ(entry.value("status", 0), 202);
      EXPECT_EQ(entry.value("bytes_in", std::uint64_t{0}), scan.size());
    }
  }
  EXPECT_GT(lines, 3);
  EXPECT_TRUE(saw_upload) << "no log line with the upload's request id " << upload_id;
  EXPECT_TRUE(paths.count("/metrics"));
  EXPECT_TRUE(paths.count("/no/such/thing"));
}

INSTANTIATE_TEST_SUITE_P(Backends, MetricsE2eTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
