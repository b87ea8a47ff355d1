#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <string>

namespace towerscan::server {
namespace {

// Runs `towerscan serve ARGS` with stderr to a file; only invocations that exit at once.
int serve(const std::string& env, const std::string& args, const std::filesystem::path& err) {
  const std::string command = env + " " + testing::towerscanBinary().string() + " serve " + args +
                              " >/dev/null 2>" + err.string();
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ServeCommand, RefusesAWideBindWithoutAToken) {
  testing::TempDir dir;
  EXPECT_EQ(serve("", "--bind 0.0.0.0 --port 0 --data-dir " + (dir / "var").string(), dir / "err"),
            2);
  EXPECT_NE(testing::readFile(dir / "err").find("set a token"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "var"));
}

TEST(ServeCommand, BadSettingsFromTheEnvironmentNameTheirKey) {
  testing::TempDir dir;
  EXPECT_EQ(serve("TOWERSCAN_WORKERS=lots", "--data-dir " + (dir / "var").string(), dir / "err"),
            2);
  EXPECT_NE(testing::readFile(dir / "err").find("workers"), std::string::npos);
}

TEST(ServeCommand, AConfigFileWithAnUnknownKeyIsRefused) {
  testing::TempDir dir;
  testing::writeFile(dir / "serve.conf", "port = 0\ncolour = blue\n");
  EXPECT_EQ(serve("", "--config " + (dir / "serve.conf").string(), dir / "err"), 2);
  EXPECT_NE(testing::readFile(dir / "err").find("colour"), std::string::npos);
}

}  // namespace
}  // namespace towerscan::server
