#pragma once
/// Helpers shared by every test suite: temporary folders and the paths the build knows.

#include <filesystem>
#include <string>

namespace towerscan::testing {

/// A fresh folder under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const {
    return path_ / name;
  }

 private:
  std::filesystem::path path_;
};

/// tests/data/real, the public real scans (a copy of shared/data/real).
[[nodiscard]] std::filesystem::path realDataDir();
/// The built `towerscan` executable.
[[nodiscard]] std::filesystem::path towerscanBinary();
/// The repository root.
[[nodiscard]] std::filesystem::path sourceDir();

/// What a run of the real `towerscan` binary printed and returned.
struct CommandRun {
  int exit_code = -1;  ///< -1 when it did not exit normally
  std::string out;     ///< what it wrote where `stderr_to` did not send it
};

/// Runs `towerscan ARGS` through the shell and collects its stdout. `stderr_to` is a
/// shell redirection target: "/dev/null", a file path, or "&1" to merge stderr into `out`.
[[nodiscard]] CommandRun runTowerscan(const std::string& args,
                                      const std::string& stderr_to = "/dev/null");

/// Writes `bytes` to `path` (binary), creating or truncating it.
void writeFile(const std::filesystem::path& path, const std::string& bytes);
/// Reads the whole file.
[[nodiscard]] std::string readFile(const std::filesystem::path& path);

}  // namespace towerscan::testing
