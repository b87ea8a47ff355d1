#include "api/RequestBodies.h"

#include "api/Problem.h"

#include <gtest/gtest.h>

#include <string>

namespace towerscan::api {
namespace {

int statusOf(std::string_view body) {
  try {
    (void)parseCheckRequest(body);
  } catch (const ApiError& e) {
    return e.status();
  }
  return 0;
}

TEST(RequestBodiesTest, CheckRequestTakesTheScansAndTheTolerance) {
  const CheckRequest a = parseCheckRequest(R"({"upper_scan": 13, "lower_scan": 14})");
  EXPECT_EQ(a.upper_scan, 13);
  EXPECT_EQ(a.lower_scan, 14);
  EXPECT_FALSE(a.tolerance_mm.has_value());  // the tower's, else the server's
  EXPECT_EQ(parseCheckRequest(R"({"upper_scan":1,"lower_scan":2,"tolerance_mm":2.5})").tolerance_mm,
            2.5);
}

TEST(RequestBodiesTest, TowerRequestTakesAToleranceOrNull) {
  EXPECT_EQ(parseTowerRequest(R"({"tolerance_mm": 7.5})").tolerance_mm, 7.5);
  EXPECT_FALSE(parseTowerRequest(R"({"tolerance_mm": null})").tolerance_mm.has_value());
  for (const char* bad :
       {R"({})", R"({"tolerance_mm": 0})", R"({"tolerance_mm": -1})", R"({"tolerance_mm": 1e999})",
        R"({"tolerance_mm": "5"})", R"({"tolerance_mm": 5, "mode": "site"})", R"([5])"}) {
    try {
      (void)parseTowerRequest(bad);
      ADD_FAILURE() << bad << " was taken";
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 400) << bad;
    }
  }
}

TEST(RequestBodiesTest, TowerRequestTakesErectionTolerancesAndLeavesTheRest) {
  const TowerRequest r =
      parseTowerRequest(R"({"verticality_ratio": 5000, "verticality_mm": null})");
  EXPECT_FALSE(r.sets_tolerance);
  ASSERT_EQ(r.erection.size(), 2U);
  EXPECT_EQ(r.erection[0].first, "verticality_ratio");
  EXPECT_EQ(r.erection[0].second, 5000.0);
  EXPECT_EQ(r.erection[1].first, "verticality_mm");
  EXPECT_FALSE(r.erection[1].second.has_value());
  EXPECT_TRUE(parseTowerRequest(R"({"tolerance_mm": 3})").erection.empty());
  for (const char* bad :
       {R"({"verticality_ratio": 0})", R"({"min_contact_ratio": 1.5})", R"({"max_shim_mm": -1})",
        R"({"corner_step_mm": "3"})", R"({"verticality": 4000})"}) {
    try {
      (void)parseTowerRequest(bad);
      ADD_FAILURE() << bad << " was taken";
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 400) << bad;
    }
  }
}

TEST(RequestBodiesTest, BadCheckBodiesAreClientErrors) {
  EXPECT_EQ(statusOf(""), 400);
  EXPECT_EQ(statusOf("{"), 400);
  // nlohmann throws out_of_range, not parse_error, for a number beyond double.
  EXPECT_EQ(statusOf("2E3333333333333"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "tolerance_mm": 1e999})"), 400);
  EXPECT_EQ(statusOf("[1, 2]"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 0, "lower_scan": 2})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1.5, "lower_scan": 2})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": "1", "lower_scan": 2})"), 400);
  // Above INT64_MAX nlohmann keeps an unsigned value that wraps negative: still refused.
  EXPECT_EQ(statusOf(R"({"upper_scan": 18446744073709551615, "lower_scan": 2})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "tolerance_mm": 0})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "tolerance_mm": "5"})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "tolerance_mm": 1e6})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 3, "lower_scan": 3})"), 422);
}

TEST(RequestBodiesTest, CheckRequestTakesThePlacement) {
  const CheckRequest plain = parseCheckRequest(R"({"upper_scan": 1, "lower_scan": 2})");
  EXPECT_EQ(plain.mode, "seated");
  EXPECT_EQ(plain.rule, "least_squares_corners");
  EXPECT_DOUBLE_EQ(plain.contact_gap_mm, 0.5);
  const CheckRequest r = parseCheckRequest(
      R"({"upper_scan": 1, "lower_scan": 2, "mode": "site", "rule": "minimax_corners", "contact_gap_mm": 0.25})");
  EXPECT_EQ(r.mode, "site");
  EXPECT_EQ(r.rule, "minimax_corners");
  EXPECT_DOUBLE_EQ(r.contact_gap_mm, 0.25);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "mode": "stacked"})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "rule": 3})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "contact_gap_mm": 0})"), 400);
  EXPECT_EQ(statusOf(R"({"upper_scan": 1, "lower_scan": 2, "contact_gap_mm": "0.5"})"), 400);
}

// {"tolerance": 20} was once taken silently as the default 10 mm.
TEST(RequestBodiesTest, AnUnknownKeyIsRefusedByName) {
  try {
    (void)parseCheckRequest(R"({"upper_scan": 1, "lower_scan": 2, "tolerance": 20})");
    FAIL() << "accepted";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_EQ(std::string(e.what()),
              "unknown key \"tolerance\" in the body (it takes upper_scan, lower_scan, "
              "tolerance_mm, mode, rule, contact_gap_mm)");
  }
}

TEST(RequestBodiesTest, DeepNestingIsRefusedBeforeParsing) {
  EXPECT_NO_THROW((void)parseJsonBody(std::string(16, '[') + std::string(16, ']')));
  try {
    (void)parseJsonBody(std::string(100000, '['));
    FAIL() << "a 100000-deep body was parsed";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_NE(std::string(e.what()).find("nested too deeply"), std::string::npos);
  }
}

int transformStatusOf(std::string_view text) {
  try {
    (void)parseStationTransform(text, "transform_2", 1000.0);
  } catch (const ApiError& e) {
    EXPECT_NE(std::string(e.what()).find("transform_2"), std::string::npos) << e.what();
    return e.status();
  }
  return 0;
}

TEST(RequestBodiesTest, StationTransformsAreRigidMatricesOrClientErrors) {
  const Eigen::Matrix4d m =
      parseStationTransform("[[0,-1,0,1.5],[1,0,0,-2],[0,0,1,0.25],[0,0,0,1]]", "t", 1000.0);
  EXPECT_EQ(m(0, 1), -1.0);
  EXPECT_EQ(m(1, 3), -2.0);
  EXPECT_EQ(transformStatusOf("[0,-1,0,1.5, 1,0,0,-2, 0,0,1,0.25, 0,0,0,1]"), 0);
  // A number nlohmann cannot hold is out_of_range, not parse_error: once a 500.
  EXPECT_EQ(transformStatusOf("[[1,0,0,2E3333333333333],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), 400);
  EXPECT_EQ(transformStatusOf("not json"), 400);
  EXPECT_EQ(transformStatusOf(""), 400);
  EXPECT_EQ(transformStatusOf(std::string(100, '[') + std::string(100, ']')), 400);
  EXPECT_EQ(transformStatusOf("[[1,0,0],[0,1,0],[0,0,1]]"), 422);
  EXPECT_EQ(transformStatusOf("[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), 422);
  EXPECT_EQ(transformStatusOf("[[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), 422);
  // Translations in metres here: 1e308 m overflows to infinity in mm; 2e7 m is 2e10 mm.
  EXPECT_EQ(transformStatusOf("[[1,0,0,1e308],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), 422);
  EXPECT_EQ(transformStatusOf("[[1,0,0,0],[0,1,0,-2e7],[0,0,1,0],[0,0,0,1]]"), 422);
  EXPECT_EQ(transformStatusOf("[[1,0,0,0],[0,1,0,5e6],[0,0,1,0],[0,0,0,1]]"), 0);  // a UTM northing
}

TEST(RequestBodiesTest, ARepeatedKeyIsRefused) {
  try {
    (void)parseCheckRequest(R"({"upper_scan": 1, "lower_scan": 2, "upper_scan": 3})");
    ADD_FAILURE() << "accepted";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_NE(std::string(e.what()).find("\"upper_scan\""), std::string::npos) << e.what();
  }
  // The same key in two objects is no repeat.
  EXPECT_NO_THROW((void)parseJsonBody(R"({"a": {"k": 1}, "b": {"k": 2}})"));
}

}  // namespace
}  // namespace towerscan::api
