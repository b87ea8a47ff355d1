#include "server/cli/Validators.h"

#include "engine/core/Error.h"
#include "server/cli/Commands.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <sstream>

namespace towerscan::server {

std::string scanFileProblem(const std::string& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (!std::filesystem::exists(status)) return path + ": no such file";
  if (std::filesystem::is_directory(status)) return path + ": is a directory, not a scan file";
  return "";
}

CLI::Validator scanFile() {
  return CLI::Validator([](std::string& path) { return scanFileProblem(path); }, "FILE");
}

int exitCodeFor(const std::exception& error) {
  const auto* engine_error = dynamic_cast<const engine::Error*>(&error);
  const bool missing_file = engine_error != nullptr &&
                            engine_error->kind() == engine::ErrorKind::NotFound &&
                            (engine_error->stage() == "io" || engine_error->stage() == "stations");
  return missing_file ? kExitUsage : kExitFailure;
}

CLI::Validator atLeast(double least, const std::string& unit) {
  std::ostringstream bound;
  bound << least << (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [bound = bound.str(), least](std::string& text) {
        double value = 0.0;
        std::istringstream in(text);
        in >> value;
        if (in.fail() || !in.eof()) return "must be a number, not \"" + text + "\"";
        if (!(value >= least)) return "must be at least " + bound + " (got " + text + ")";
        return std::string();
      },
      ">= " + bound.str());
}

namespace {

// A file name ending in `extension` (lower case; the name may be in any case).
CLI::Validator fileNameEnding(const std::string& extension, const std::string& what) {
  return CLI::Validator(
      [extension, what](std::string& name) {
        std::string lower = name;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (lower.size() > extension.size() && lower.ends_with(extension)) return std::string();
        return name + ": " + what + "'s name ends in " + extension;
      },
      "FILE" + extension);
}

}  // namespace

CLI::Validator svgFileName() {
  return fileNameEnding(".svg", "an SVG picture");
}

CLI::Validator pdfFileName() {
  return fileNameEnding(".pdf", "a PDF report");
}

}  // namespace towerscan::server
