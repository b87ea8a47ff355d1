// `towerscan check --pdf` and `towerscan erect --pdf`: the signed reports of real runs, read
// back with poppler against the same run's --json figures and the scans' SHA-256.
#include "api/Svg.h"
#include "storage/Sha256.h"
#include "tests/support/PdfSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <regex>
#include <sstream>
#include <string>

namespace towerscan::server {
namespace {

using nlohmann::json;

std::string sha256Of(const std::filesystem::path& file) {
  storage::Sha256 hash;
  hash.update(testing::readFile(file));
  return hash.hexDigest();
}

// As the report prints it (never "-0.00"), with the regex's dot escaped.
std::string figure(const json& value, int decimals) {
  return std::regex_replace(api::fixed(value.get<double>(), decimals), std::regex("\\."), "\\.");
}

TEST(PdfCommand, CheckPdfCarriesTheJsonFiguresAndTheScansSha256) {
  testing::TempDir dir;
  const auto pair = dir / "pair";
  ASSERT_EQ(testing::runTowerscan("synth " + pair.string() + " --points 300000 --seed 2").exit_code,
            0);
  const auto pdf = dir / "check.pdf";
  const testing::CommandRun run = testing::runTowerscan(
      "check " + (pair / "upper.ply").string() + " " + (pair / "lower.ply").string() +
      " --threads 2 --json --tolerance-mm 5 --project 'Bridge X' --tower T1 --pdf " + pdf.string());
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.out;
  const json doc = json::parse(run.out);
  const int pages = testing::pdfPages(pdf);
  ASSERT_GE(pages, 3);
  for (int page = 1; page <= pages; ++page)
    EXPECT_GT(testing::pageInk(pdf, page, dir.path()), 0.002) << "page " << page;
  const std::string text = testing::pdfText(pdf);
  EXPECT_NE(text.find(doc["within_tolerance"].get<bool>() ? "PASS: within tolerance"
                                                          : "FAIL: out of tolerance"),
            std::string::npos);
  for (const json& p : doc["pairs"]) {
    const double error = p["error_mm"].get<double>();
    const std::regex row(p["corner"].get<std::string>() + " +" + figure(p["error_mm"], 2) + " +" +
                         figure(p["dx_mm"], 2) + " .*" + (error > 5.0 ? "FAIL" : "pass"));
    EXPECT_TRUE(std::regex_search(text, row)) << p.dump() << "\n" << text;
  }
  for (const char* scan : {"upper.ply", "lower.ply"})
    EXPECT_NE(text.find(sha256Of(pair / scan)), std::string::npos) << scan;
  for (const std::string expected : {"Bridge X", "5.00 mm on each corner", "Gap map",
                                     "Check picture", "Method parameters", "Inspector's name"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected;

  const testing::CommandRun bad = testing::runTowerscan(
      "check " + (pair / "upper.ply").string() + " " + (pair / "lower.ply").string() + " --pdf " +
          (dir / "report.txt").string(),
      "&1");
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("a PDF report's name ends in .pdf"), std::string::npos) << bad.out;
}

TEST(PdfCommand, ErectPdfListsEveryJointAsTheJsonDoes) {
  testing::TempDir dir;
  const auto tower = dir / "tower";
  ASSERT_EQ(testing::runTowerscan("synth-tower " + tower.string() +
                                  " --segments 3 --points 600000 --seed 2 --threads 2")
                .exit_code,
            0);
  const json truth = json::parse(testing::readFile(tower / "truth.json"));
  std::ostringstream args;
  args << "erect --json --threads 2 --tower T7 --pdf " << (dir / "erection.pdf").string();
  for (const json& f : truth["segments"]) args << ' ' << (tower / f.get<std::string>()).string();
  args.precision(17);
  for (const json& x : truth["design_x"])
    args << " --design-x " << x[0].get<double>() << ',' << x[1].get<double>() << ','
         << x[2].get<double>();
  const testing::CommandRun run = testing::runTowerscan(args.str());
  ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 3) << run.out;
  const json doc = json::parse(run.out);
  const auto pdf = dir / "erection.pdf";
  ASSERT_GE(testing::pdfPages(pdf), 2);
  EXPECT_GT(testing::pageInk(pdf, 1, dir.path()), 0.002);
  const std::string text = testing::pdfText(pdf);
  EXPECT_NE(text.find(doc["pass"].get<bool>() ? "PASS: the tower is within its tolerances"
                                              : "FAIL: the tower is out of its tolerances"),
            std::string::npos);
  for (const json& j : doc["joints"]) {
    if (j["lean_mrad"].is_null()) continue;
    const std::string figures =
        figure(j["height_mm"], 0) + " +" + figure(j["axis_offset_mm"][0], 2) + ", " +
        figure(j["axis_offset_mm"][1], 2) + " +" + figure(j["verticality_limit_mm"], 2) + " +" +
        figure(j["lean_mrad"], 3);
    EXPECT_TRUE(std::regex_search(text, std::regex(figures))) << figures << "\n" << text;
  }
  for (const json& f : truth["segments"])
    EXPECT_NE(text.find(sha256Of(tower / f.get<std::string>())), std::string::npos);
  EXPECT_TRUE(std::regex_search(text, std::regex("Tower +T7")));
  EXPECT_NE(text.find("faces.band_mm = 60"), std::string::npos);
}

}  // namespace
}  // namespace towerscan::server
