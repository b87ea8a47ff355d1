#pragma once
/// Shared pieces of the scan readers (internal to engine/io).

#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"

#include <Eigen/Core>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::engine::io_detail {

/// "PLY", "PCD", ... as used in messages.
[[nodiscard]] std::string formatLabel(ScanFormat format);

/// The Error every reader throws: "<file> (<FORMAT>): <problem>", stage "io.<format>".
[[nodiscard]] Error readError(const std::filesystem::path& path, ScanFormat format,
                              const std::string& problem, ErrorKind kind = ErrorKind::InvalidInput);

/// Collects points in file units into a Cloud in millimetres. The origin is the first
/// finite point (or a hint) rounded to whole metres, so floats relative to it keep
/// sub-micrometre steps across a tower segment even 1e7 mm from the scan origin.
class CloudBuilder {
 public:
  /// `progress` (may be null) hears of every kProgressStride points added.
  explicit CloudBuilder(Units units, const ProgressFn* progress = nullptr)
      : units_(units),
        scale_mm_(unitScaleMm(units)),
        progress_(progress && *progress ? progress : nullptr) {}
  static constexpr std::size_t kProgressStride = std::size_t{1} << 18;

  /// Uses the centre of these bounds (file units) as origin, when finite.
  void originHint(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  /// Reserves room for `points`; large clouds are backed by transparent huge pages where the
  /// kernel allows, which halves the time spent faulting in a 30M-point cloud.
  void reserve(std::size_t points);

  /// Adds a point in file units; NaN or Inf coordinates are counted and dropped.
  void add(double x, double y, double z) {
    if (!has_origin_) {
      if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) {
        ++dropped_;
        return;
      }
      setOrigin({x * scale_mm_, y * scale_mm_, z * scale_mm_});
    }
    const LocalPoint p(static_cast<float>(x * scale_mm_ - cloud_.origin_mm.x()),
                       static_cast<float>(y * scale_mm_ - cloud_.origin_mm.y()),
                       static_cast<float>(z * scale_mm_ - cloud_.origin_mm.z()));
    // NaN and Inf stay non-finite as floats; so does anything beyond float range.
    if (!p.allFinite()) {
      ++dropped_;
      return;
    }
    cloud_.points.push_back(p);
    if (progress_ && cloud_.points.size() % kProgressStride == 0) reportProgress();
  }
  [[nodiscard]] std::size_t size() const { return cloud_.points.size(); }

  /// Moves the cloud into a ScanData; throws (naming file and format) when no point is left,
  /// and warns about dropped points.
  [[nodiscard]] ScanData finish(const std::filesystem::path& path, ScanFormat format,
                                std::size_t header_points);

 private:
  void setOrigin(const Eigen::Vector3d& p_mm);
  /// Calls progress_ with the share of the reserved points; throws when it cancels.
  void reportProgress() const;

  Units units_;
  double scale_mm_;
  bool has_origin_ = false;
  std::size_t dropped_ = 0;
  const ProgressFn* progress_;
  std::size_t expected_ = 0;  ///< points reserved
  Cloud cloud_;
};

/// Walks text front to back. Lines end at '\n' ("\r\n" works too); fields are separated
/// by blanks, tabs, commas or semicolons.
class TextCursor {
 public:
  TextCursor(const char* begin, const char* end) : begin_(begin), pos_(begin), end_(end) {}
  /// Starts at `pos` inside [begin, end), so line numbers count from `begin`.
  TextCursor(const char* begin, const char* pos, const char* end)
      : begin_(begin), pos_(pos), end_(end) {}

  [[nodiscard]] bool atEnd() const { return pos_ >= end_; }
  [[nodiscard]] const char* position() const { return pos_; }
  [[nodiscard]] std::size_t offset() const { return static_cast<std::size_t>(pos_ - begin_); }
  /// 1-based line number of the current position (counts newlines: for messages only).
  [[nodiscard]] std::size_t lineNumber() const;

  /// Skips separators, but not the end of the line.
  void skipSeparators() {
    while (pos_ < end_ &&
           (*pos_ == ' ' || *pos_ == '\t' || *pos_ == ',' || *pos_ == ';' || *pos_ == '\r')) {
      ++pos_;
    }
  }
  [[nodiscard]] bool atLineEnd() {
    skipSeparators();
    return pos_ >= end_ || *pos_ == '\n';
  }
  /// Moves past the next '\n' (or to the end).
  void nextLine();
  /// Skips empty lines.
  void skipBlankLines();
  /// The current line without its line end; does not move.
  [[nodiscard]] std::string_view restOfLine() const;

  /// Parses one number field; nullopt (position unchanged) if the field is not a number.
  [[nodiscard]] std::optional<double> number() {
    skipSeparators();
    const char* start = pos_;
    if (start < end_ && *start == '+') ++start;
    double value = 0.0;
    const auto result = std::from_chars(start, end_, value);
    if (result.ec == std::errc::result_out_of_range) {
      // 1e999 or 1e-999: strtod gives the signed infinity or the zero, as IEEE would.
      value = std::strtod(std::string(start, result.ptr).c_str(), nullptr);
    } else if (result.ec != std::errc{}) {
      return std::nullopt;
    }
    if (result.ptr < end_ && !isSeparatorOrEnd(*result.ptr)) return std::nullopt;
    pos_ = result.ptr;
    return value;
  }
  /// Parses one non-negative integer field.
  [[nodiscard]] std::optional<std::uint64_t> integer() {
    skipSeparators();
    std::uint64_t value = 0;
    const auto result = std::from_chars(pos_, end_, value);
    if (result.ec != std::errc{}) return std::nullopt;
    if (result.ptr < end_ && !isSeparatorOrEnd(*result.ptr)) return std::nullopt;
    pos_ = result.ptr;
    return value;
  }
  /// Skips one field of any content.
  void skipField() {
    skipSeparators();
    while (pos_ < end_ && !isSeparatorOrEnd(*pos_)) ++pos_;
  }

 private:
  static bool isSeparatorOrEnd(char c) {
    return c == ' ' || c == '\t' || c == ',' || c == ';' || c == '\r' || c == '\n';
  }
  const char* begin_;
  const char* pos_;
  const char* end_;
};

/// Shown in messages: at most `max` characters of `text`, printable.
/// The blank-separated words of a header line (spaces, tabs, a trailing CR).
[[nodiscard]] std::vector<std::string_view> words(std::string_view line);

[[nodiscard]] std::string excerpt(std::string_view text, std::size_t max = 40);

}  // namespace towerscan::engine::io_detail
