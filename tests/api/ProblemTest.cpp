#include "api/Problem.h"

#include "engine/core/Error.h"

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

TEST(ProblemTest, UnknownExceptionsLeakNothing) {
  const Problem p = problemFrom(std::runtime_error("secret /etc/path in a stack"));
  EXPECT_EQ(p.status, 500);
  EXPECT_EQ(p.detail.find("/etc"), std::string::npos);
}

}  // namespace
}  // namespace towerscan::api
