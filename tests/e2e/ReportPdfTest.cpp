// End-to-end test of the signed report: GET /api/v1/assembly-checks/{id}/report.pdf of the
// real `towerscan serve`, read back with poppler against the check's JSON and the scans'
// SHA-256, and its problem answers.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/PdfSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <regex>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-report-token";

void expectProblem(const httplib::Result& res, int status) {
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, status) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_EQ(json::parse(res->body, nullptr, false).value("status", 0), status) << res->body;
}

json upload(httplib::Client& client, const std::string& query, const std::filesystem::path& file) {
  auto res = client.Put("/api/v1/scans?" + query, readFile(file), "application/octet-stream");
  EXPECT_TRUE(res && res->status == 202) << (res ? res->body : "no answer");
  return res ? json::parse(res->body, nullptr, false) : json();
}

// As the report prints it: two decimals, never "-0.00".
std::string twoDecimals(const json& value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", value.get<double>());
  return std::string(text) == "-0.00" ? "0.00" : text;
}

struct ReportPdfE2eTest : BackendTest {};

TEST_P(ReportPdfE2eTest, ServiceReportCarriesTheCheckFiguresAndTheScansSha256) {
  const auto pair = dir / "pair";
  ASSERT_EQ(runTowerscan("synth " + pair.string() + " --points 200000 --seed 1").exit_code, 0);
  ServerProcess server(dir / "var", kToken, {"--workers", "1", "--threads-per-job", "1"});
  auto client = server.client();
  const json a = upload(client, "tower=T%C3%9C1&segment=S13&order=13&units=mm", pair / "upper.ply");
  const json b = upload(client, "tower=T%C3%9C1&segment=S14&order=14&units=mm", pair / "lower.ply");
  // Queued behind the two and cancelled: a check on it fails at once, and has no report.
  const json c = upload(client, "tower=T%C3%9C1&segment=X&units=mm", pair / "lower.ply");
  ASSERT_EQ(client.Delete("/api/v1/jobs/" + c["job_id"].dump())->status, 200);
  auto failed = client.Post("/api/v1/assembly-checks",
                            json{{"upper_scan", a["scan_id"]}, {"lower_scan", c["scan_id"]}}.dump(),
                            "application/json");
  ASSERT_TRUE(failed);
  ASSERT_EQ(failed->status, 422) << failed->body;
  const std::string failed_link = failed->get_header_value("Location");
  const auto no_report = client.Get(failed_link + "/report.pdf");
  expectProblem(no_report, 409);
  EXPECT_EQ(json::parse(no_report->body)["instance"], failed_link);
  expectProblem(client.Get("/api/v1/assembly-checks/999/report.pdf"), 404);
  expectProblem(server.anonymousClient().Get(failed_link + "/report.pdf"), 401);

  ASSERT_EQ(waitForJob(client, a["job_id"])["state"], "succeeded");
  ASSERT_EQ(waitForJob(client, b["job_id"])["state"], "succeeded");
  auto created = client.Post(
      "/api/v1/assembly-checks",
      json{{"upper_scan", a["scan_id"]}, {"lower_scan", b["scan_id"]}, {"tolerance_mm", 10}}.dump(),
      "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const json report = json::parse(created->body);
  const std::string link = report["links"]["self"];
  expectProblem(client.Get(link + "/report.pdf?project=%01"), 400);

  const auto res = client.Get(link + "/report.pdf?project=Bridge%20%3CX%3E");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/pdf");
  EXPECT_EQ(res->get_header_value("Content-Disposition"),
            "inline; filename=\"assembly-check-" + report["id"].dump() + ".pdf\"");
  writeFile(dir / "report.pdf", res->body);
  const int pages = pdfPages(dir / "report.pdf");
  ASSERT_GE(pages, 3);
  for (int page = 1; page <= pages; ++page)
    EXPECT_GT(pageInk(dir / "report.pdf", page, dir.path()), 0.002) << "page " << page;
  const std::string text = pdfText(dir / "report.pdf");
  EXPECT_NE(text.find(report["within_tolerance"].get<bool>() ? "PASS: within tolerance"
                                                             : "FAIL: out of tolerance"),
            std::string::npos);
  for (const json& p : report["pairs"]) {
    const std::regex row(p["corner"].get<std::string>() + " +" + twoDecimals(p["error_mm"]) + " +" +
                         twoDecimals(p["dx_mm"]) + " ");
    EXPECT_TRUE(std::regex_search(text, row)) << p.dump() << "\n" << text;
  }
  for (const json* scan : {&a, &b}) {
    const json stored = body(client.Get("/api/v1/scans/" + (*scan)["scan_id"].dump()));
    EXPECT_NE(text.find(stored["sha256"].get<std::string>()), std::string::npos) << stored.dump();
  }
  for (const std::string& expected :
       {std::string("Bridge <X>"), std::string("TÜ1"),
        "S13 (order 13), scan " + a["scan_id"].dump(), report["id"].dump() + " (manual), created ",
        std::string("Inspector's name")})
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  EXPECT_EQ(server.terminate(), 0) << server.log();
}

INSTANTIATE_TEST_SUITE_P(Backends, ReportPdfE2eTest, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
