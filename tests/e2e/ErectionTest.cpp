// A tower's erection over real HTTP against `towerscan serve`: a synthetic three-segment tower
// uploaded segment by segment, GET /towers/{tower}/erection against `towerscan erect --json` on
// the same files, the tower's own tolerances (PUT), the elevation picture, and a missing segment.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/PdfSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-token-erection";

// The erection once no segment is waiting for its analysis (null after three minutes).
json settledErection(httplib::Client& client, const std::string& tower) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  while (std::chrono::steady_clock::now() < deadline) {
    const json doc = body(client.Get("/api/v1/towers/" + tower + "/erection"));
    bool waiting = !doc.is_object();
    for (const auto& s : doc.value("segments", json::array())) {
      const std::string problem = s["problem"].is_string() ? s["problem"].get<std::string>() : "";
      waiting = waiting || problem.find("is queued") != std::string::npos ||
                problem.find("is running") != std::string::npos;
    }
    if (!waiting) return doc;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  return nullptr;
}

struct Erection : BackendTest {};

TEST_P(Erection, TheStoredTowersErectionIsTheCommandLinesAndFollowsItsSegments) {
  const auto out = dir / "tower";
  const std::string synth = towerscanBinary().string() + " synth-tower " + out.string() +
                            " --segments 3 --points 400000 --seed 2 --threads 1 2>/dev/null "
                            ">/dev/null";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  const json truth = json::parse(readFile(out / "truth.json"));
  std::vector<std::string> files;
  std::string cli_args;
  std::string hints;
  for (std::size_t k = 0; k < 3; ++k) {
    files.push_back((out / truth["segments"][k].get<std::string>()).string());
    cli_args += " " + files.back();
    hints += " --design-x " + designX(truth["design_x"][k]);
  }
  cli_args += hints;
  const CommandRun cli = runTowerscan("erect --json --threads 1" + cli_args, "/dev/null");
  ASSERT_TRUE(cli.exit_code == 0 || cli.exit_code == 3) << cli.out;
  const json want = json::parse(cli.out);

  ServerProcess server(dir / "var", kToken, {"--workers", "2", "--threads-per-job", "1"});
  auto client = server.client();
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string target = "/api/v1/scans?tower=T1&segment=S" + std::to_string(k + 1) +
                               "&order=" + std::to_string(k + 1) +
                               "&units=mm&design_x=" + designX(truth["design_x"][k]);
    auto res = client.Put(target, readFile(files[k]), "application/octet-stream");
    ASSERT_TRUE(res && res->status == 202) << (res ? res->body : "no answer");
  }
  const json got = settledErection(client, "T1");
  ASSERT_TRUE(got.is_object());
  ASSERT_EQ(got["joints"].size(), 2U) << got.dump();
  for (std::size_t i = 0; i < 2; ++i) {
    const json& g = got["joints"][i];
    const json& w = want["joints"][i];
    ASSERT_TRUE(g["seated"].get<bool>()) << g.dump();
    for (int a = 0; a < 2; ++a) {
      EXPECT_NEAR(g["axis_offset_mm"][a].get<double>(), w["axis_offset_mm"][a].get<double>(), 1e-3);
    }
    EXPECT_NEAR(g["lean_mrad"].get<double>(), w["lean_mrad"].get<double>(), 1e-4);
    EXPECT_EQ(g["pass"], w["pass"]);
  }
  ASSERT_TRUE(got["top"].is_object());
  EXPECT_NEAR(got["top"]["height_mm"].get<double>(), want["top"]["height_mm"].get<double>(), 1e-3);
  EXPECT_EQ(got["pass"], want["pass"]);
  EXPECT_EQ(got["segments"][0]["scan"], 1);
  EXPECT_EQ(got["segments"][0]["sha256"].get<std::string>().size(), 64U);

  // The tower's own verticality: a bound no tower misses.
  auto put = client.Put("/api/v1/towers/T1", R"({"verticality_mm": 1000})", "application/json");
  ASSERT_TRUE(put && put->status == 200) << (put ? put->body : "no answer");
  EXPECT_EQ(json::parse(put->body)["erection"]["sources"]["verticality"], "tower");
  const json loose = body(client.Get("/api/v1/towers/T1/erection"));
  EXPECT_EQ(loose["tolerances"]["verticality_mm"], 1000.0);
  EXPECT_EQ(loose["joints"][1]["verticality_limit_mm"], 1000.0);
  EXPECT_TRUE(loose["joints"][1]["vertical_pass"].get<bool>());
  put = client.Put("/api/v1/towers/T1", R"({"min_contact_ratio": 2})", "application/json");
  ASSERT_TRUE(put);
  EXPECT_EQ(put->status, 400) << put->body;

  const auto svg = client.Get("/api/v1/towers/T1/erection.svg");
  ASSERT_TRUE(svg && svg->status == 200);
  EXPECT_EQ(svg->get_header_value("Content-Type"), "image/svg+xml");
  EXPECT_NE(svg->body.find("class=\"funnel\""), std::string::npos);
  std::size_t marks = 0;
  for (std::size_t at = svg->body.find("class=\"joint\""); at != std::string::npos;
       at = svg->body.find("class=\"joint\"", at + 1)) {
    ++marks;
  }
  EXPECT_EQ(marks, 2U * 4U);  // two views: the base, two joints and the top

  // The signed report: every segment's file by its SHA-256, each joint, the project named.
  const auto pdf = client.Get("/api/v1/towers/T1/erection/report.pdf?project=Bridge%20X");
  ASSERT_TRUE(pdf && pdf->status == 200) << (pdf ? pdf->body : "no answer");
  EXPECT_EQ(pdf->get_header_value("Content-Type"), "application/pdf");
  writeFile(dir / "erection.pdf", pdf->body);
  const int pages = pdfPages(dir / "erection.pdf");
  ASSERT_GE(pages, 1);
  for (int page = 1; page <= pages; ++page)
    EXPECT_GT(pageInk(dir / "erection.pdf", page, dir.path()), 0.002) << "page " << page;
  const std::string text = pdfText(dir / "erection.pdf");
  for (const json& segment : got["segments"])
    EXPECT_NE(text.find(segment["sha256"].get<std::string>()), std::string::npos) << text;
  EXPECT_NE(text.find("Bridge X"), std::string::npos) << text;
  EXPECT_NE(text.find(loose["pass"].get<bool>() ? "PASS" : "FAIL"), std::string::npos) << text;
  EXPECT_EQ(client.Get("/api/v1/towers/T1/erection/report.pdf?project=%01")->status, 400);
  EXPECT_EQ(client.Get("/api/v1/towers/nope/erection/report.pdf")->status, 404);

  // Segment 5 without segment 4: the chain breaks visibly above segment 3.
  auto res = client.Put("/api/v1/scans?tower=T1&segment=S5&order=5&units=mm&design_x=" +
                            designX(truth["design_x"][0]),
                        readFile(files[0]), "application/octet-stream");
  ASSERT_TRUE(res && res->status == 202);
  const json broken = settledErection(client, "T1");
  ASSERT_EQ(broken["joints"].size(), 3U);
  EXPECT_FALSE(broken["joints"][2]["seated"].get<bool>());
  EXPECT_TRUE(broken["joints"][2]["axis_offset_mm"].is_null());
  EXPECT_TRUE(broken["top"].is_null());
  EXPECT_FALSE(broken["pass"].get<bool>());

  EXPECT_EQ(client.Get("/api/v1/towers/nope/erection")->status, 404);
}

INSTANTIATE_TEST_SUITE_P(Backends, Erection, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
