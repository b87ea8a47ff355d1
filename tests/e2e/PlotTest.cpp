// End-to-end tests of the pictures: the plot.svg routes of the real `towerscan serve` and
// the --svg option of `towerscan check` and `towerscan analyze`.

#include "tests/api/PlotTestSupport.h"
#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-plot-token";

// One synthetic pair (the default scene at 200k points), made once for the suite.
struct Pair {
  TempDir dir;
  std::filesystem::path upper;
  std::filesystem::path lower;
};

const Pair& pair() {
  static const std::unique_ptr<Pair> made = [] {
    auto p = std::make_unique<Pair>();
    const auto out = p->dir / "pair";
    const CommandRun synth = runTowerscan("synth " + out.string() + " --points 200000 --seed 1");
    if (synth.exit_code != 0) throw std::runtime_error("synth failed");
    p->upper = out / "upper.ply";
    p->lower = out / "lower.ply";
    return p;
  }();
  return *made;
}

// The text the picture shows beside a corner for this pair of the JSON report.
std::string errorText(const json& pair, double tolerance_mm) {
  char text[96];
  const double error = pair["error_mm"].get<double>();
  if (error > tolerance_mm) {
    std::snprintf(text, sizeof text, "✗ %.2f mm (over %.2f mm)", error, tolerance_mm);
  } else {
    std::snprintf(text, sizeof text, "%.2f mm", error);
  }
  return text;
}

// The picture shows the report's four corner errors, each by its corner.
void expectCornerErrors(const std::string& svg, const json& report) {
  ASSERT_EQ(report["pairs"].size(), 4u) << report.dump();
  const double tolerance = report["tolerance_mm"].get<double>();
  for (const json& p : report["pairs"]) {
    const std::string corner = p["corner"].get<std::string>();
    EXPECT_EQ(elementText(svg, "corner-" + corner), corner);
    EXPECT_EQ(elementText(svg, "error-" + corner), errorText(p, tolerance)) << corner;
  }
  EXPECT_EQ(elementText(svg, "verdict"), report["within_tolerance"].get<bool>()
                                             ? "PASS: within tolerance"
                                             : "FAIL: out of tolerance ✗");
}

void expectProblem(const httplib::Result& res, int status) {
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, status) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  const json problem = json::parse(res->body, nullptr, false);
  EXPECT_EQ(problem.value("status", 0), status) << res->body;
  EXPECT_FALSE(problem.value("detail", "").empty());
}

json upload(httplib::Client& client, const std::string& query, const std::filesystem::path& file) {
  auto res = client.Put("/api/v1/scans?" + query, readFile(file), "application/octet-stream");
  EXPECT_TRUE(res && res->status == 202) << (res ? res->body : "no answer");
  return res ? json::parse(res->body, nullptr, false) : json();
}

TEST(PlotCliE2eTest, CliCheckSvgShowsTheSameCornerErrorsAsJson) {
  const Pair& p = pair();
  TempDir dir;
  const auto svg_file = dir / "check.svg";
  const CommandRun run = runTowerscan("check " + p.upper.string() + " " + p.lower.string() +
                                      " --json --svg " + svg_file.string());
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.out;
  const json report = json::parse(run.out);
  const std::string svg = readFile(svg_file);
  EXPECT_TRUE(wellFormedXml(svg));
  expectCornerErrors(svg, report);
  EXPECT_NE(elementText(svg, "title-segments").find(p.upper.string()), std::string::npos);
  EXPECT_NE(elementText(svg, "exaggeration").find("error vectors × "), std::string::npos);

  // analyze --svg: one picture per face found, the face's name before the extension.
  const CommandRun faces =
      runTowerscan("analyze " + p.upper.string() + " --json --svg " + (dir / "faces.svg").string());
  ASSERT_EQ(faces.exit_code, 0);
  const json analysis = json::parse(faces.out);  // --json keeps stdout JSON only
  for (const char* side : {"upper", "lower"}) {
    const auto file = dir / (std::string("faces-") + side + ".svg");
    ASSERT_EQ(std::filesystem::exists(file), !analysis[side].is_null()) << side;
    if (analysis[side].is_null()) continue;
    const std::string face_svg = readFile(file);
    EXPECT_TRUE(wellFormedXml(face_svg));
    EXPECT_EQ(elementText(face_svg, "corner-bottom_left"), "bottom_left");
  }
}

struct PlotE2eTest : BackendTest {};

TEST_P(PlotE2eTest, ServicePicturesAnswerSvgOrProblems) {
  const Pair& p = pair();
  ServerProcess server(dir / "var", kToken, {"--workers", "1", "--threads-per-job", "1"});
  auto client = server.client();
  const json a = upload(client, "tower=T%3C%261%3E&segment=S13&order=13&units=mm", p.upper);
  const json b = upload(client, "tower=T%3C%261%3E&segment=S14&order=14&units=mm", p.lower);
  // A third scan whose job is cancelled while queued behind the two: it is never analysed.
  const json c = upload(client, "tower=T%3C%261%3E&segment=X&units=mm", p.lower);
  const auto cancel = client.Delete("/api/v1/jobs/" + std::to_string(c["job_id"].get<int>()));
  ASSERT_TRUE(cancel);
  ASSERT_EQ(cancel->status, 200) << cancel->body;
  const std::string c_scan = std::to_string(c["scan_id"].get<int>());
  // A truncated scan, queued too: the check asked for now fails when its job does.
  TempDir bad;
  const std::string bytes = readFile(p.lower);
  writeFile(bad / "cut.ply", bytes.substr(0, bytes.size() / 3));
  const json d = upload(client, "tower=T%3C%261%3E&segment=Y&units=mm", bad / "cut.ply");
  auto doomed = client.Post("/api/v1/assembly-checks",
                            json{{"upper_scan", a["scan_id"]}, {"lower_scan", d["scan_id"]}}.dump(),
                            "application/json");
  ASSERT_TRUE(doomed);
  ASSERT_EQ(doomed->status, 202) << doomed->body;
  const std::string doomed_link = json::parse(doomed->body)["links"]["self"];

  // A check on the cancelled scan fails at once, naming the cancel.
  auto on_cancelled = client.Post(
      "/api/v1/assembly-checks",
      json{{"upper_scan", a["scan_id"]}, {"lower_scan", c["scan_id"]}}.dump(), "application/json");
  expectProblem(on_cancelled, 422);
  EXPECT_NE(on_cancelled->body.find("cancelled"), std::string::npos) << on_cancelled->body;
  // A check waiting for an analysis has no picture yet; neither has an unanalysed face.
  auto pending = client.Post(
      "/api/v1/assembly-checks",
      json{{"upper_scan", b["scan_id"]}, {"lower_scan", d["scan_id"]}}.dump(), "application/json");
  ASSERT_TRUE(pending);
  ASSERT_EQ(pending->status, 202) << pending->body;
  const std::string pending_link = json::parse(pending->body)["links"]["self"];
  const auto waiting = client.Get(pending_link + "/plot.svg");
  expectProblem(waiting, 409);
  EXPECT_EQ(json::parse(waiting->body)["instance"], pending_link);
  EXPECT_EQ(body(client.Get(pending_link))["state"], "pending");
  expectProblem(client.Get("/api/v1/scans/" + c_scan + "/faces/upper/plot.svg"), 409);
  expectProblem(client.Get("/api/v1/scans/999/faces/upper/plot.svg"), 404);
  expectProblem(client.Get("/api/v1/assembly-checks/999/plot.svg"), 404);

  ASSERT_EQ(waitForJob(client, a["job_id"])["state"], "succeeded");
  ASSERT_EQ(waitForJob(client, b["job_id"])["state"], "succeeded");
  ASSERT_EQ(waitForJob(client, d["job_id"])["state"], "failed");
  // The worker fails the scan's checks just after its job.
  json doomed_doc;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  do {
    doomed_doc = body(client.Get(doomed_link));
  } while (doomed_doc["state"] == "pending" && std::chrono::steady_clock::now() < deadline);
  ASSERT_EQ(doomed_doc["state"], "failed") << doomed_doc.dump();
  const auto failed = client.Get(doomed_link + "/plot.svg");
  expectProblem(failed, 409);
  EXPECT_NE(json::parse(failed->body)["detail"].get<std::string>().find(" failed: "),
            std::string::npos)
      << failed->body;
  auto created = client.Post(
      "/api/v1/assembly-checks",
      json{{"upper_scan", a["scan_id"]}, {"lower_scan", b["scan_id"]}, {"tolerance_mm", 10}}.dump(),
      "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const json report = json::parse(created->body);
  const auto plot = client.Get(report["links"]["self"].get<std::string>() + "/plot.svg");
  ASSERT_TRUE(plot);
  ASSERT_EQ(plot->status, 200) << plot->body;
  EXPECT_EQ(plot->get_header_value("Content-Type"), "image/svg+xml; charset=utf-8");
  EXPECT_TRUE(wellFormedXml(plot->body));
  expectCornerErrors(plot->body, report);
  EXPECT_EQ(elementText(plot->body, "title"),
            "Assembly check " + report["id"].dump() + " · tower T&lt;&amp;1&gt;");
  EXPECT_EQ(plot->body.find("T<&1>"), std::string::npos);
  EXPECT_NE(elementText(plot->body, "title-figures")
                .find("date " + report["created_at"].get<std::string>()),
            std::string::npos);

  // Each face found has a picture with its stored points; a face not found answers 404.
  for (const json* scan : {&a, &b}) {
    const std::string id = std::to_string((*scan)["scan_id"].get<int>());
    const json analysis = body(client.Get("/api/v1/scans/" + id + "/analysis"));
    for (const char* side : {"upper", "lower"}) {
      const auto face = client.Get("/api/v1/scans/" + id + "/faces/" + side + "/plot.svg");
      if (analysis[side].is_null()) {
        expectProblem(face, 404);
        continue;
      }
      ASSERT_TRUE(face);
      ASSERT_EQ(face->status, 200) << face->body;
      EXPECT_EQ(face->get_header_value("Content-Type"), "image/svg+xml; charset=utf-8");
      EXPECT_TRUE(wellFormedXml(face->body));
      EXPECT_NE(elementText(face->body, "title-points").find(" drawn, an even sample"),
                std::string::npos)
          << elementText(face->body, "title-points");
      EXPECT_EQ(elementText(face->body, "corner-top_right"), "top_right");
    }
  }
  EXPECT_EQ(server.terminate(), 0) << server.log();
}

INSTANTIATE_TEST_SUITE_P(Backends, PlotE2eTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
