#include "engine/io/ReadSupport.h"

#include <sys/mman.h>

#include <algorithm>
#include <cctype>
#include <cstring>

namespace towerscan::engine::io_detail {

std::string formatLabel(ScanFormat format) {
  std::string label(formatName(format));
  std::transform(label.begin(), label.end(), label.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return label;
}

Error readError(const std::filesystem::path& path, ScanFormat format, const std::string& problem,
                ErrorKind kind) {
  return Error("io." + std::string(formatName(format)),
               path.string() + " (" + formatLabel(format) + "): " + problem, kind);
}

void CloudBuilder::reserve(std::size_t points) {
  expected_ = points;
  cloud_.points.reserve(points);
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(cloud_.points.data());
  const std::uintptr_t end = begin + cloud_.points.capacity() * sizeof(LocalPoint);
  const std::uintptr_t first = (begin + kHugePage - 1) / kHugePage * kHugePage;
  const std::uintptr_t last = end / kHugePage * kHugePage;
  // Only a hint: without THP the pages stay small and nothing else changes.
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

void CloudBuilder::reportProgress() const {
  const double share = expected_ > 0 ? std::min(1.0, static_cast<double>(cloud_.points.size()) /
                                                         static_cast<double>(expected_))
                                     : 0.0;
  if (!(*progress_)("read", share)) throw Error("read", "cancelled", ErrorKind::Cancelled);
}

void CloudBuilder::originHint(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d centre = 0.5 * (lo + hi) * scale_mm_;
  if (centre.allFinite()) setOrigin(centre);
}

void CloudBuilder::setOrigin(const Eigen::Vector3d& p_mm) {
  cloud_.origin_mm = (p_mm / 1000.0).array().round().matrix() * 1000.0;
  has_origin_ = true;
}

ScanData CloudBuilder::finish(const std::filesystem::path& path, ScanFormat format,
                              std::size_t header_points) {
  if (cloud_.points.empty()) {
    if (dropped_ > 0) {
      throw readError(path, format,
                      "all " + std::to_string(dropped_) + " points have NaN or Inf coordinates");
    }
    throw readError(path, format, "the file holds no points");
  }
  ScanData data;
  data.format = format;
  data.units = units_;
  data.header_points = header_points;
  data.dropped_nonfinite = dropped_;
  if (dropped_ > 0) {
    data.warnings.push_back("dropped " + std::to_string(dropped_) + " of " +
                            std::to_string(dropped_ + cloud_.points.size()) +
                            " points with NaN or Inf coordinates (no return)");
  }
  data.cloud = std::move(cloud_);
  return data;
}

std::size_t TextCursor::lineNumber() const {
  return 1 + static_cast<std::size_t>(std::count(begin_, pos_, '\n'));
}

void TextCursor::nextLine() {
  const void* newline = std::memchr(pos_, '\n', static_cast<std::size_t>(end_ - pos_));
  pos_ = newline == nullptr ? end_ : static_cast<const char*>(newline) + 1;
}

void TextCursor::skipBlankLines() {
  while (pos_ < end_) {
    const char* line = pos_;
    if (!atLineEnd()) {
      pos_ = line;
      return;
    }
    nextLine();
  }
}

std::string_view TextCursor::restOfLine() const {
  const void* newline = std::memchr(pos_, '\n', static_cast<std::size_t>(end_ - pos_));
  const char* stop = newline == nullptr ? end_ : static_cast<const char*>(newline);
  if (stop > pos_ && stop[-1] == '\r') --stop;
  return {pos_, static_cast<std::size_t>(stop - pos_)};
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string excerpt(std::string_view text, std::size_t max) {
  std::string out;
  for (char c : text.substr(0, max)) {
    out += (c >= 32 && c < 127) ? c : '?';
  }
  if (text.size() > max) out += "...";
  return out;
}

}  // namespace towerscan::engine::io_detail
