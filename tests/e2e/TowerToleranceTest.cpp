// The tolerance of the automatic checks, per tower (PUT /api/v1/towers/{tower}) and by the
// server's default (--check-tolerance-mm), and the server's analysis parameters
// (--analysis-params, --seed), over real HTTP against `towerscan serve`.

#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "e2e-token-tolerance";

// Uploads the pair as segments S13 and S14 of `tower` and returns its automatic check's
// report once computed (null after two minutes).
json automaticCheck(httplib::Client& client, const std::string& tower,
                    const std::string& upper_bytes, const std::string& lower_bytes) {
  for (const auto& [segment, bytes] :
       {std::pair{"S13&order=13", &upper_bytes}, std::pair{"S14&order=14", &lower_bytes}}) {
    auto res = client.Put("/api/v1/scans?tower=" + tower + "&segment=" + segment + "&units=mm",
                          *bytes, "application/octet-stream");
    EXPECT_TRUE(res && res->status == 202) << (res ? res->body : "no answer");
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  while (std::chrono::steady_clock::now() < deadline) {
    const json checks = body(client.Get("/api/v1/towers/" + tower + "/assembly-checks"));
    if (checks.is_object() && !checks["assembly_checks"].empty()) {
      const json doc =
          body(client.Get("/api/v1/assembly-checks/" +
                          std::to_string(checks["assembly_checks"][0]["id"].get<int>())));
      if (doc.value("state", "") != "pending") return doc;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return nullptr;
}

struct TowerTolerance : BackendTest {};

TEST_P(TowerTolerance, TheAutomaticCheckTakesTheTowersToleranceElseTheServersDefault) {
  const auto out = dir / "pair";
  const std::string synth = towerscanBinary().string() + " synth " + out.string() +
                            " --points 200000 --seed 1 2>/dev/null >/dev/null";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  const std::string upper = readFile(out / "upper.ply");
  const std::string lower = readFile(out / "lower.ply");

  ServerProcess server(dir / "var", kToken,
                       {"--workers", "2", "--threads-per-job", "1", "--check-tolerance-mm", "500"});
  auto client = server.client();
  // T1 has a tolerance no real pair meets; T2 keeps the server's generous default.
  auto put = client.Put("/api/v1/towers/T1", R"({"tolerance_mm": 0.001})", "application/json");
  ASSERT_TRUE(put);
  ASSERT_EQ(put->status, 200) << put->body;
  EXPECT_EQ(json::parse(put->body)["tolerance_mm"], 0.001);
  EXPECT_EQ(json::parse(put->body)["tolerance_source"], "tower");

  const json strict = automaticCheck(client, "T1", upper, lower);
  const json lenient = automaticCheck(client, "T2", upper, lower);
  ASSERT_EQ(strict.value("state", ""), "succeeded") << strict.dump();
  ASSERT_EQ(lenient.value("state", ""), "succeeded") << lenient.dump();
  EXPECT_EQ(strict["tolerance_mm"], 0.001);
  EXPECT_FALSE(strict["within_tolerance"].get<bool>());
  EXPECT_EQ(lenient["tolerance_mm"], 500.0);
  EXPECT_TRUE(lenient["within_tolerance"].get<bool>());
  // The same pair: only the tolerance differs.
  EXPECT_EQ(strict["max_error_mm"], lenient["max_error_mm"]);

  const json towers = body(client.Get("/api/v1/towers"));
  ASSERT_EQ(towers["towers"].size(), 2u);
  EXPECT_EQ(towers["towers"][0]["tolerance_source"], "tower");
  EXPECT_EQ(towers["towers"][1]["tolerance_mm"], 500.0);
  EXPECT_EQ(towers["towers"][1]["tolerance_source"], "server");

  // null goes back to the default; a bad value is the client's error.
  put = client.Put("/api/v1/towers/T1", R"({"tolerance_mm": null})", "application/json");
  ASSERT_TRUE(put);
  EXPECT_EQ(json::parse(put->body)["tolerance_source"], "server");
  for (const char* bad :
       {R"({"tolerance_mm": 0})", R"({"tolerance_mm": "5"})", R"({})", R"({"tolerance": 5})"}) {
    put = client.Put("/api/v1/towers/T1", bad, "application/json");
    ASSERT_TRUE(put);
    EXPECT_EQ(put->status, 400) << bad << ": " << put->body;
  }
}

struct ServerParams : BackendTest {};

TEST_P(ServerParams, TheServersAnalysisParametersReachTheJobsAndTheirChecks) {
  const auto out = dir / "pair";
  const std::string synth = towerscanBinary().string() + " synth " + out.string() +
                            " --points 200000 --seed 1 2>/dev/null >/dev/null";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  ServerProcess server(
      dir / "var", kToken,
      {"--workers", "2", "--threads-per-job", "1", "--seed", "7", "--analysis-params",
       "faces.face_tolerance_mm=2.5;denoising.ground.enabled=false"});
  auto client = server.client();
  const json check =
      automaticCheck(client, "T1", readFile(out / "upper.ply"), readFile(out / "lower.ply"));
  ASSERT_EQ(check.value("state", ""), "succeeded") << check.dump();
  // Analysed in the job's child process, checked in the server: both with the same values.
  const json analysis = body(
      client.Get("/api/v1/scans/" + std::to_string(check["upper_scan"].get<int>()) + "/analysis"));
  for (const json* method : {&analysis.at("method"), &check.at("method")}) {
    EXPECT_EQ(method->at("faces").at("face_tolerance_mm"), 2.5) << method->dump();
    EXPECT_EQ(method->at("denoising").at("ground").at("enabled"), false);
    EXPECT_EQ(method->at("seed"), 7);
  }
}

TEST_P(ServerParams, AnUnknownParameterStopsTheServerAtStartNamingIt) {
  const CommandRun run = runTowerscan(
      "serve --port 0 --data-dir " + (dir / "var").string() + " --analysis-params faces.nothing=1",
      "&1");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.out.find("faces.nothing"), std::string::npos) << run.out;
}

INSTANTIATE_TEST_SUITE_P(Backends, ServerParams, bothBackends(), backendName);
INSTANTIATE_TEST_SUITE_P(Backends, TowerTolerance, bothBackends(), backendName);

}  // namespace
}  // namespace towerscan::testing
