#include "api/Problem.h"

#include "engine/core/Error.h"
#include "storage/Database.h"
#include "storage/ScanFiles.h"
#include "tests/support/TestSupport.h"

#include <cerrno>

#include <gtest/gtest.h>

namespace towerscan::api {
namespace {

TEST(ProblemTest, EngineErrorsMapByKindAndKeepTheirStage) {
  const engine::Error error("io.ply", "truncated data", engine::ErrorKind::InvalidInput);
  const Problem p = problemFrom(error);
  EXPECT_EQ(p.status, 422);
  EXPECT_EQ(p.detail, "io.ply: truncated data");
  EXPECT_EQ(p.toJson()["title"], "Unprocessable Content");
}

TEST(ProblemTest, AFullDiskIs507WhereverItStrikes) {
  constexpr int kSqliteFull = 13;  // SQLITE_FULL, as the database reports it
  EXPECT_EQ(problemFrom(storage::DbError("database or disk is full", kSqliteFull)).status, 507);
  EXPECT_EQ(problemFrom(storage::FileError("write: No space left on device", ENOSPC)).status, 507);
  EXPECT_EQ(problemFrom(storage::DbError("disk I/O error", 10)).status, 500);
  EXPECT_EQ(problemFrom(storage::DbError("database or disk is full", kSqliteFull)).title,
            "Insufficient Storage");
}

TEST(ProblemTest, TypesAreUrisByStatusOrByTheCauseAHandlerNames) {
  EXPECT_EQ(problemFrom(ApiError(404, "no scan")).type, "urn:towerscan:problem:not-found");
  EXPECT_EQ(problemFrom(ApiError(409, "wait", "not-analysed")).type,
            "urn:towerscan:problem:not-analysed");
  EXPECT_EQ(problemFrom(std::runtime_error("x")).type, "urn:towerscan:problem:internal");
  EXPECT_EQ(problemFrom(engine::Error("io", "bad", engine::ErrorKind::InvalidInput)).type,
            "urn:towerscan:problem:unprocessable");
}

TEST(ProblemTest, EveryStatusTypeIsDocumented) {
  const std::string doc = testing::readFile(testing::sourceDir() / "docs" / "API.md");
  for (const int status :
       {400, 401, 403, 404, 405, 408, 409, 411, 413, 414, 415, 422, 429, 431, 500, 501, 503, 507}) {
    const std::string type = makeProblem(status, "x").type;
    EXPECT_NE(doc.find("`" + type + "`"), std::string::npos) << type << " is not in docs/API.md";
  }
}

TEST(ProblemTest, UnknownExceptionsLeakNothing) {
  const Problem p = problemFrom(std::runtime_error("secret /etc/path in a stack"));
  EXPECT_EQ(p.status, 500);
  EXPECT_EQ(p.detail.find("/etc"), std::string::npos);
}

}  // namespace
}  // namespace towerscan::api
