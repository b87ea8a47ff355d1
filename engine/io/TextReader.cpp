// XYZ / PTS / CSV reader: one pass over the mapped file with std::from_chars.
#include "engine/io/TextReader.h"

#include "engine/core/Stopwatch.h"
#include "engine/io/MappedFile.h"
#include "engine/io/ReadSupport.h"

#include <algorithm>
#include <string>

namespace towerscan::engine {
namespace {

using io_detail::TextCursor;

constexpr std::size_t kReleaseEvery = std::size_t{1} << 16;  // lines between page releases

bool isComment(std::string_view line) {
  return line.substr(0, 1) == "#" || line.substr(0, 2) == "//";
}

}  // namespace

ScanData readText(const std::filesystem::path& path, const ReadParams& params, ScanFormat as) {
  const Stopwatch stopwatch;
  io_detail::MappedFile file(path, "io." + std::string(formatName(as)));
  std::string_view text = file.view();
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark

  io_detail::CloudBuilder builder(params.units.value_or(Units::Millimetres), &params.progress);
  builder.reserve(file.countLines());
  TextCursor cursor(text.data(), text.data() + text.size());
  std::optional<std::uint64_t> declared;  // PTS count line
  std::size_t data_lines = 0;
  bool first = true;
  while (true) {
    cursor.skipBlankLines();
    if (cursor.atEnd()) break;
    const char* line_start = cursor.position();
    const std::optional<double> x = cursor.number();
    const std::optional<double> y = x ? cursor.number() : std::nullopt;
    const std::optional<double> z = y ? cursor.number() : std::nullopt;
    if (!z) {
      TextCursor line(line_start, text.data() + text.size());
      const std::string_view content = line.restOfLine();
      if (isComment(content)) {
        cursor.nextLine();
        continue;
      }
      if (first) {
        first = false;
        if (auto count = line.integer(); count && line.atLineEnd()) {
          // PTS: the point count. Refuse one the file cannot hold ("0 0 0\n" per point).
          if (*count > text.size() / 6) {
            throw io_detail::readError(path, as,
                                       "the count line declares " + std::to_string(*count) +
                                           " points, more than the file could hold");
          }
          declared = count;
        }
        if (declared || !x || !y) {
          cursor.nextLine();
          continue;
        }
      }
      const std::size_t line_no =
          1 + static_cast<std::size_t>(std::count(text.data(), line_start, '\n'));
      throw io_detail::readError(path, as,
                                 "line " + std::to_string(line_no) +
                                     ": expected at least 3 numbers (x y z), found \"" +
                                     io_detail::excerpt(content) + "\"");
    }
    first = false;
    builder.add(*x, *y, *z);
    ++data_lines;
    cursor.nextLine();
    if (data_lines % kReleaseEvery == 0) file.releaseBefore(cursor.offset());
  }
  if (declared && *declared != data_lines) {
    throw io_detail::readError(path, as,
                               "the count line declares " + std::to_string(*declared) +
                                   " points but the file holds " + std::to_string(data_lines));
  }
  ScanData result = builder.finish(path, as, data_lines);
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
