#include "engine/io/ScanReader.h"

#include "engine/core/Error.h"
#include "engine/core/Stopwatch.h"
#include "engine/io/E57Reader.h"
#include "engine/io/LasReader.h"
#include "engine/io/PcdReader.h"
#include "engine/io/PlyReader.h"
#include "engine/io/PtxReader.h"
#include "engine/io/ReadSupport.h"
#include "engine/io/TextReader.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <fstream>

namespace towerscan::engine {
namespace {

using io_detail::TextCursor;

bool isText(ScanFormat f) {
  return f == ScanFormat::Xyz || f == ScanFormat::Pts || f == ScanFormat::Csv;
}

bool isLas(ScanFormat f) {
  return f == ScanFormat::Las || f == ScanFormat::Laz;
}

std::string lowerCase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

/// The numbers a text line starts with, and whether it holds anything else.
struct LineShape {
  std::size_t numbers = 0;
  bool only_numbers = true;
  bool single_integer = false;
  bool has_comma = false;
};

LineShape shapeOf(std::string_view line) {
  LineShape shape;
  shape.has_comma = line.find(',') != std::string_view::npos;
  TextCursor integer_cursor(line.data(), line.data() + line.size());
  shape.single_integer = integer_cursor.integer().has_value() && integer_cursor.atLineEnd();
  TextCursor cursor(line.data(), line.data() + line.size());
  while (!cursor.atLineEnd()) {
    if (!cursor.number()) {
      shape.only_numbers = false;
      break;
    }
    ++shape.numbers;
  }
  return shape;
}

bool startsWith(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

std::optional<ScanFormat> sniffText(std::string_view head, bool whole_file) {
  if (head.find('\0') != std::string_view::npos) return std::nullopt;
  std::vector<std::string_view> lines;
  TextCursor cursor(head.data(), head.data() + head.size());
  while (lines.size() < 12) {
    cursor.skipBlankLines();
    if (cursor.atEnd()) break;
    const std::string_view line = cursor.restOfLine();
    cursor.nextLine();
    // The last line of a cut-off head may be partial.
    if (cursor.atEnd() && !whole_file) break;
    if (startsWith(line, "#") || startsWith(line, "//")) continue;
    lines.push_back(line);
  }
  if (lines.empty()) return std::nullopt;
  std::vector<LineShape> shapes;
  for (auto line : lines) shapes.push_back(shapeOf(line));

  const auto numbersOnly = [&](std::size_t i, std::size_t n) {
    return i < shapes.size() && shapes[i].only_numbers && shapes[i].numbers == n;
  };
  if (shapes.size() >= 10 && shapes[0].single_integer && shapes[1].single_integer) {
    bool ptx = true;
    for (std::size_t i = 2; i < 6; ++i) ptx = ptx && numbersOnly(i, 3);
    for (std::size_t i = 6; i < 10; ++i) ptx = ptx && numbersOnly(i, 4);
    if (ptx) return ScanFormat::Ptx;
  }
  std::size_t first_data = 0;
  if (shapes[0].single_integer) {
    if (shapes.size() == 1 || shapes[1].numbers >= 3) return ScanFormat::Pts;
    return std::nullopt;
  }
  if (shapes[0].numbers < 3) first_data = 1;  // a header line
  if (first_data >= shapes.size() || shapes[first_data].numbers < 3) return std::nullopt;
  return shapes[first_data].has_comma ? ScanFormat::Csv : ScanFormat::Xyz;
}

}  // namespace

std::string_view formatName(ScanFormat format) {
  switch (format) {
    case ScanFormat::Ply:
      return "ply";
    case ScanFormat::Pcd:
      return "pcd";
    case ScanFormat::Xyz:
      return "xyz";
    case ScanFormat::Pts:
      return "pts";
    case ScanFormat::Csv:
      return "csv";
    case ScanFormat::Ptx:
      return "ptx";
    case ScanFormat::Las:
      return "las";
    case ScanFormat::Laz:
      return "laz";
    case ScanFormat::E57:
      return "e57";
  }
  return "?";
}

std::optional<ScanFormat> formatFromExtension(const std::filesystem::path& path) {
  const std::string ext = lowerCase(path.extension().string());
  static constexpr std::array<std::pair<std::string_view, ScanFormat>, 11> kExtensions = {{
      {".ply", ScanFormat::Ply},
      {".pcd", ScanFormat::Pcd},
      {".xyz", ScanFormat::Xyz},
      {".txt", ScanFormat::Xyz},
      {".asc", ScanFormat::Xyz},
      {".pts", ScanFormat::Pts},
      {".csv", ScanFormat::Csv},
      {".ptx", ScanFormat::Ptx},
      {".las", ScanFormat::Las},
      {".laz", ScanFormat::Laz},
      {".e57", ScanFormat::E57},
  }};
  for (const auto& [name, format] : kExtensions) {
    if (ext == name) return format;
  }
  return std::nullopt;
}

ScanFormat sniffFormat(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) {
    throw Error("io", path.string() + ": is a directory, not a scan file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error("io",
                path.string() +
                    (std::filesystem::exists(path) ? ": cannot open the file" : ": no such file"),
                std::filesystem::exists(path) ? ErrorKind::InvalidInput : ErrorKind::NotFound);
  }
  std::string head(std::size_t{1} << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const bool whole_file = in.eof();
  if (head.empty()) throw Error("io", path.string() + ": the file is empty (no points)");

  const std::string_view view = head;
  if (startsWith(view, "ply\n") || startsWith(view, "ply\r\n")) return ScanFormat::Ply;
  if (startsWith(view, "ASTM-E57")) return ScanFormat::E57;
  if (startsWith(view, "LASF")) {
    // LASzip marks compressed point formats with bit 7 (or bit 6) of the format byte.
    if (view.size() > 104 && (static_cast<unsigned char>(view[104]) & 0xC0U) != 0) {
      return ScanFormat::Laz;
    }
    return ScanFormat::Las;
  }
  {
    TextCursor cursor(view.data(), view.data() + view.size());
    while (!cursor.atEnd()) {
      cursor.skipBlankLines();
      const std::string_view line = cursor.restOfLine();
      if (startsWith(line, "# .PCD")) return ScanFormat::Pcd;
      if (!startsWith(line, "#")) {
        if (startsWith(line, "VERSION") || startsWith(line, "FIELDS")) return ScanFormat::Pcd;
        break;
      }
      cursor.nextLine();
    }
  }
  if (auto text = sniffText(view, whole_file)) return *text;
  throw Error("io", path.string() +
                        ": unknown format: the content is none of PLY, PCD, XYZ, PTS, CSV, PTX, "
                        "LAS, LAZ or E57 (it starts with \"" +
                        io_detail::excerpt(view, 24) + "\")");
}

Units defaultUnits(ScanFormat format) {
  return format == ScanFormat::Ptx || format == ScanFormat::E57 ? Units::Metres
                                                                : Units::Millimetres;
}

ScanData readScan(const std::filesystem::path& path, const ReadParams& params) {
  const Stopwatch stopwatch;
  const ScanFormat sniffed = sniffFormat(path);
  const std::optional<ScanFormat> claimed =
      params.format ? params.format : formatFromExtension(path);
  ScanFormat format = sniffed;
  if (claimed) {
    if (isText(*claimed) && isText(sniffed)) {
      format = *claimed;
    } else if (!(*claimed == sniffed || (isLas(*claimed) && isLas(sniffed)))) {
      const std::string source = params.format ? "the requested format" : "the extension";
      throw Error("io", path.string() + ": " + source + " says " +
                            io_detail::formatLabel(*claimed) + " but the content is " +
                            io_detail::formatLabel(sniffed));
    }
  }

  ReadParams resolved = params;
  resolved.units =
      format == ScanFormat::E57 ? Units::Metres : params.units.value_or(defaultUnits(format));
  ScanData data;
  switch (format) {
    case ScanFormat::Ply:
      data = readPly(path, resolved);
      break;
    case ScanFormat::Pcd:
      data = readPcd(path, resolved);
      break;
    case ScanFormat::Xyz:
    case ScanFormat::Pts:
    case ScanFormat::Csv:
      data = readText(path, resolved, format);
      break;
    case ScanFormat::Ptx:
      data = readPtx(path, resolved);
      break;
    case ScanFormat::Las:
    case ScanFormat::Laz:
      data = readLas(path, resolved);
      break;
    case ScanFormat::E57:
      data = readE57(path, resolved);
      break;
  }
  if (format == ScanFormat::E57 && params.units == Units::Millimetres) {
    data.warnings.emplace_back(
        "E57 coordinates are metres by the standard: read as metres, not "
        "as the millimetres asked for");
  }
  data.elapsed_ms = stopwatch.elapsedMs();
  return data;
}

}  // namespace towerscan::engine
