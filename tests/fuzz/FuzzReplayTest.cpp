// Replays every seed and every kept fuzz finding through the libFuzzer entry points, built
// with the ordinary compiler, so `make test` guards the fixed inputs without clang.
#include "tests/fuzz/FuzzTargets.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace towerscan::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> filesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string bytesOf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Outcome replay(const NamedTarget& target, const fs::path& file) {
  const std::string bytes = bytesOf(file);
  return target.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

fs::path fuzzDir() {
  return testing::sourceDir() / "tests" / "fuzz";
}

class FuzzReplay : public ::testing::TestWithParam<NamedTarget> {};

TEST_P(FuzzReplay, EverySeedIsAValidInput) {
  const auto seeds = filesIn(fuzzDir() / "corpus" / std::string(GetParam().name));
  ASSERT_FALSE(seeds.empty());
  for (const auto& seed : seeds) {
    SCOPED_TRACE(seed.string());
    // Anything but a clean rejection escapes as an exception.
    EXPECT_EQ(replay(GetParam(), seed), Outcome::Accepted);
  }
}

TEST_P(FuzzReplay, EveryFindingIsHandledCleanly) {
  for (const auto& finding : filesIn(fuzzDir() / "regressions" / std::string(GetParam().name))) {
    SCOPED_TRACE(finding.string());
    EXPECT_NO_THROW((void)replay(GetParam(), finding));
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzReplay, ::testing::ValuesIn(kTargets),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(FuzzReplayLayout, EveryFolderNamesATarget) {
  for (const char* kind : {"corpus", "regressions"}) {
    if (!fs::is_directory(fuzzDir() / kind)) continue;
    for (const auto& entry : fs::directory_iterator(fuzzDir() / kind)) {
      const std::string name = entry.path().filename().string();
      EXPECT_TRUE(std::any_of(std::begin(kTargets), std::end(kTargets),
                              [&](const NamedTarget& t) { return t.name == name; }))
          << kind << "/" << name << " is no fuzz target";
    }
  }
}

}  // namespace
}  // namespace towerscan::fuzz
