#pragma once
/// Reading the PDF reports in tests with poppler's tools: the text (pdftotext -layout) and
/// each page drawn (pdftoppm), as PNG and as a grey image whose ink is counted.

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

namespace towerscan::testing {

/// stdout of a shell command, and whether it exited 0.
inline bool shell(const std::string& command, std::string* out = nullptr) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return false;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  std::string text;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  const int status = pclose(pipe);
  if (out != nullptr) *out = text;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

/// The PDF's text, laid out as on the page (table rows stay on one line).
inline std::string pdfText(const std::filesystem::path& pdf) {
  std::string text;
  EXPECT_TRUE(shell("pdftotext -layout '" + pdf.string() + "' -", &text)) << text;
  return text;
}

/// The PDF's page count, from pdfinfo; 0 when it cannot read the file.
inline int pdfPages(const std::filesystem::path& pdf) {
  std::string info;
  if (!shell("pdfinfo '" + pdf.string() + "'", &info)) return 0;
  std::istringstream lines(info);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("Pages:", 0) == 0) return std::stoi(line.substr(6));
  }
  return 0;
}

/// Draws page `page` as PNG with pdftoppm and checks its signature; then as a grey image and
/// returns the share of its pixels darker than mid-grey (a blank page gives 0).
inline double pageInk(const std::filesystem::path& pdf, int page,
                      const std::filesystem::path& dir) {
  const std::string range = " -f " + std::to_string(page) + " -l " + std::to_string(page);
  const auto png = dir / ("page-" + std::to_string(page));
  std::string log;
  EXPECT_TRUE(shell(
      "pdftoppm -png -r 50 -singlefile" + range + " '" + pdf.string() + "' '" + png.string() + "'",
      &log))
      << log;
  const std::string png_bytes = readFile(png.string() + ".png");
  EXPECT_EQ(png_bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const auto pgm = dir / ("grey-" + std::to_string(page));
  EXPECT_TRUE(shell(
      "pdftoppm -gray -r 50 -singlefile" + range + " '" + pdf.string() + "' '" + pgm.string() + "'",
      &log))
      << log;
  std::istringstream in(readFile(pgm.string() + ".pgm"));
  std::string magic;
  int width = 0;
  int height = 0;
  int max = 0;
  in >> magic >> width >> height >> max;
  in.get();
  EXPECT_EQ(magic, "P5");
  if (magic != "P5" || width <= 0 || height <= 0) return 0.0;
  std::size_t dark = 0;
  const std::size_t total = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  for (std::size_t i = 0; i < total; ++i) {
    const int value = in.get();
    if (value >= 0 && value < max / 2) ++dark;
  }
  return static_cast<double>(dark) / static_cast<double>(total);
}

}  // namespace towerscan::testing
