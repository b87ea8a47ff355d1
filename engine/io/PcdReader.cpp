// PCD reader: PCL's pcl::PCDReader decodes binary and binary_compressed (LZF) bodies; ASCII
// bodies are parsed here, because PCL reads unparsable values as 0 without a word.
// The header is checked here first, so counts the file cannot hold are refused before PCL
// allocates anything.
#include "engine/io/PcdReader.h"

#include "engine/core/Stopwatch.h"
#include "engine/io/MappedFile.h"
#include "engine/io/ReadSupport.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <array>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace towerscan::engine {
namespace {

constexpr ScanFormat kPcd = ScanFormat::Pcd;

// The largest point accepted, bytes: PCL's largest descriptor point (SHOT1344, 1344 floats
// plus a reference frame) is under 6 KB; a scan's x y z intensity rgb normal is 40.
constexpr std::size_t kMaxPointBytes = 16 * 1024;

// LZF, the binary_compressed coding, writes at best a 3-byte back-reference for 264 bytes
// of output, so a block cannot unpack to more than 88 times its size. A header that claims
// more would make PCL allocate the claimed size from a few hundred bytes of file.
constexpr std::size_t kMaxLzfRatio = 88;

struct PcdLayout {
  std::size_t points = 0;
  std::size_t point_bytes = 0;
  std::size_t fields = 0;
  std::vector<std::string> names;
  std::vector<std::size_t> counts;  // values per field
  std::string data;                 // ascii, binary or binary_compressed
  std::size_t data_offset = 0;
};

std::optional<std::size_t> toSize(std::string_view word) {
  std::size_t value = 0;
  const auto result = std::from_chars(word.data(), word.data() + word.size(), value);
  if (result.ec != std::errc{} || result.ptr != word.data() + word.size()) return std::nullopt;
  return value;
}

PcdLayout parseLayout(const std::filesystem::path& path, std::string_view file) {
  PcdLayout layout;
  std::vector<std::size_t> sizes;
  std::vector<std::size_t> counts;
  std::optional<std::size_t> width;
  std::optional<std::size_t> height;
  std::optional<std::size_t> points;
  std::size_t pos = 0;
  const auto bad = [&](const std::string& why) {
    return io_detail::readError(path, kPcd, "header: " + why);
  };
  while (layout.data.empty()) {
    const std::size_t newline = file.find('\n', pos);
    if (newline == std::string_view::npos) throw bad("no DATA line");
    const auto w = io_detail::words(file.substr(pos, newline - pos));
    pos = newline + 1;
    if (w.empty() || w[0].front() == '#') continue;
    const auto numbers = [&](std::vector<std::size_t>& out) {
      for (std::size_t i = 1; i < w.size(); ++i) {
        const auto value = toSize(w[i]);
        if (!value) throw bad(std::string(w[0]) + " holds a non-integer");
        out.push_back(*value);
      }
    };
    const auto single = [&]() {
      if (w.size() != 2 || !toSize(w[1])) throw bad(std::string(w[0]) + " needs one integer");
      return *toSize(w[1]);
    };
    if (w[0] == "FIELDS") {
      layout.fields = w.size() - 1;
      for (std::size_t i = 1; i < w.size(); ++i) layout.names.emplace_back(w[i]);
    } else if (w[0] == "SIZE") {
      numbers(sizes);
    } else if (w[0] == "COUNT") {
      numbers(counts);
    } else if (w[0] == "WIDTH") {
      width = single();
    } else if (w[0] == "HEIGHT") {
      height = single();
    } else if (w[0] == "POINTS") {
      points = single();
    } else if (w[0] == "DATA") {
      if (w.size() != 2) throw bad("DATA needs one word");
      layout.data = std::string(w[1]);
    }
  }
  layout.data_offset = pos;
  if (layout.fields == 0 || sizes.size() != layout.fields ||
      (!counts.empty() && counts.size() != layout.fields)) {
    throw bad("FIELDS, SIZE and COUNT disagree");
  }
  if (!points && !(width && height)) throw bad("no POINTS, WIDTH or HEIGHT");
  if (width && height && *height != 0 &&
      *width > std::numeric_limits<std::size_t>::max() / *height) {
    throw bad("WIDTH x HEIGHT overflows");
  }
  layout.points = points ? *points : *width * *height;
  if (width && height && points && *width * *height != *points) {
    throw bad("POINTS " + std::to_string(*points) +
              " is not WIDTH x HEIGHT = " + std::to_string(*width * *height));
  }
  for (std::size_t i = 0; i < layout.fields; ++i) {
    const std::size_t count = counts.empty() ? 1 : counts[i];
    if (sizes[i] > 8 || count > 1'000'000) throw bad("implausible SIZE or COUNT");
    layout.point_bytes += sizes[i] * count;
    layout.counts.push_back(count);
  }
  if (layout.point_bytes > kMaxPointBytes) {
    throw bad("a point of " + std::to_string(layout.point_bytes) + " bytes is more than the " +
              std::to_string(kMaxPointBytes) + " a scan's fields can need");
  }
  return layout;
}

void checkBodySize(const std::filesystem::path& path, std::string_view file,
                   const PcdLayout& layout) {
  const std::size_t left = file.size() - layout.data_offset;
  const auto refuse = [&](std::size_t need) {
    return io_detail::readError(
        path, kPcd,
        "truncated data: the header declares " + std::to_string(layout.points) +
            " points needing " + std::to_string(need) + " bytes of " + layout.data +
            " data, but only " + std::to_string(left) + " bytes follow the header");
  };
  if (layout.point_bytes == 0) return;
  if (layout.data == "binary") {
    if (layout.points > left / layout.point_bytes) throw refuse(layout.points * layout.point_bytes);
  } else if (layout.data == "binary_compressed") {
    if (left < 8) throw refuse(8);
    std::array<std::uint32_t, 2> sizes{};
    std::memcpy(sizes.data(), file.data() + layout.data_offset, sizeof sizes);
    if (sizes[0] > left - 8) throw refuse(std::size_t{sizes[0]} + 8);
    if (sizes[1] > std::size_t{sizes[0]} * kMaxLzfRatio + 16) {
      throw io_detail::readError(path, kPcd,
                                 "the compressed block of " + std::to_string(sizes[0]) +
                                     " bytes claims to unpack to " + std::to_string(sizes[1]) +
                                     " bytes, more than LZF's " + std::to_string(kMaxLzfRatio) +
                                     "-fold maximum");
    }
    if (layout.points > std::numeric_limits<std::size_t>::max() / layout.point_bytes ||
        sizes[1] != layout.points * layout.point_bytes) {
      throw io_detail::readError(path, kPcd,
                                 "the compressed block unpacks to " + std::to_string(sizes[1]) +
                                     " bytes, but the header declares " +
                                     std::to_string(layout.points) + " points of " +
                                     std::to_string(layout.point_bytes) + " bytes");
    }
  } else if (layout.data == "ascii") {
    // Each value takes at least a digit and a separator.
    std::size_t values = 0;
    for (const std::size_t count : layout.counts) values += count;
    if (layout.points > left / (2 * values)) throw refuse(layout.points * 2 * values);
  } else {
    throw io_detail::readError(path, kPcd, "unknown DATA encoding \"" + layout.data + "\"");
  }
}

const pcl::PCLPointField* findField(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (const auto& field : blob.fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

double fieldValue(const pcl::PCLPointField& field, const std::uint8_t* point) {
  if (field.datatype == pcl::PCLPointField::FLOAT64) {
    double value;
    std::memcpy(&value, point + field.offset, sizeof value);
    return value;
  }
  float value;
  std::memcpy(&value, point + field.offset, sizeof value);
  return value;
}

/// PCL turns unparsable ASCII values into 0 silently, so ASCII bodies are parsed here.
void readAsciiBody(const std::filesystem::path& path, std::string_view file,
                   const PcdLayout& layout, io_detail::CloudBuilder& builder) {
  std::array<std::optional<std::size_t>, 3> column;  // value index of x, y, z
  std::size_t values = 0;
  for (std::size_t f = 0; f < layout.fields; ++f) {
    for (std::size_t axis = 0; axis < 3; ++axis) {
      if (layout.names[f] == std::string(1, static_cast<char>('x' + axis)) &&
          layout.counts[f] == 1) {
        column[axis] = values;
      }
    }
    values += layout.counts[f];
  }
  if (!column[0] || !column[1] || !column[2]) {
    throw io_detail::readError(path, kPcd, "no x, y and z fields");
  }
  builder.reserve(layout.points);
  io_detail::TextCursor cursor(file.data(), file.data() + layout.data_offset,
                               file.data() + file.size());
  for (std::size_t i = 0; i < layout.points; ++i) {
    cursor.skipBlankLines();
    if (cursor.atEnd()) {
      throw io_detail::readError(path, kPcd,
                                 "truncated data: " + std::to_string(i) + " of " +
                                     std::to_string(layout.points) + " points");
    }
    std::array<double, 3> point{};
    for (std::size_t v = 0; v < values; ++v) {
      const auto value = cursor.number();
      if (!value) {
        throw io_detail::readError(path, kPcd,
                                   "line " + std::to_string(cursor.lineNumber()) + ": expected " +
                                       std::to_string(values) + " numbers, found \"" +
                                       io_detail::excerpt(cursor.restOfLine()) + "\"");
      }
      for (std::size_t axis = 0; axis < 3; ++axis) {
        if (column[axis] == v) point[axis] = *value;
      }
    }
    builder.add(point[0], point[1], point[2]);
    cursor.nextLine();
  }
}

}  // namespace

ScanData readPcd(const std::filesystem::path& path, const ReadParams& params) {
  const Stopwatch stopwatch;
  PcdLayout layout;
  io_detail::CloudBuilder builder(params.units.value_or(Units::Millimetres));
  {
    io_detail::MappedFile file(path, "io.pcd");
    layout = parseLayout(path, file.view());
    checkBodySize(path, file.view(), layout);
    if (layout.points == 0) {
      throw io_detail::readError(path, kPcd, "the header declares 0 points");
    }
    if (layout.data == "ascii") {
      readAsciiBody(path, file.view(), layout, builder);
      ScanData result = builder.finish(path, kPcd, layout.points);
      result.elapsed_ms = stopwatch.elapsedMs();
      return result;
    }
  }

  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f sensor_origin;
  Eigen::Quaternionf sensor_orientation;
  int version = 0;
  pcl::PCDReader reader;
  // PCL parses the header again its own way (it stops at the first line it does not know,
  // ignores a WIDTH x HEIGHT without POINTS), and its decoder crashes on sizes other than
  // the ones checked above: refuse a header that PCL reads differently.
  bool same_header = false;
  try {
    int data_type = -1;
    unsigned int data_idx = 0;
    same_header = reader.readHeader(path.string(), blob, sensor_origin, sensor_orientation, version,
                                    data_type, data_idx) >= 0 &&
                  data_idx == layout.data_offset &&
                  data_type == (layout.data == "binary" ? 1 : 2) &&
                  std::size_t{blob.width} * blob.height == layout.points &&
                  blob.point_step == layout.point_bytes && blob.fields.size() == layout.fields;
  } catch (const std::exception&) {
    // same_header stays false
  }
  if (!same_header) {
    throw io_detail::readError(path, kPcd,
                               "header: PCL's decoder reads it differently (an unknown or "
                               "misplaced line, or no POINTS line)");
  }
  int status = -1;
  try {
    status = reader.read(path.string(), blob, sensor_origin, sensor_orientation, version);
  } catch (const std::exception& e) {
    throw io_detail::readError(path, kPcd, std::string("cannot decode the data: ") + e.what());
  }
  if (status < 0)
    throw io_detail::readError(path, kPcd, "cannot decode the data (see PCL's message)");

  const std::array<const pcl::PCLPointField*, 3> xyz = {findField(blob, "x"), findField(blob, "y"),
                                                        findField(blob, "z")};
  for (const auto* field : xyz) {
    if (field == nullptr) throw io_detail::readError(path, kPcd, "no x, y and z fields");
    const bool real = field->datatype == pcl::PCLPointField::FLOAT32 ||
                      field->datatype == pcl::PCLPointField::FLOAT64;
    if (!real || field->offset + (field->datatype == pcl::PCLPointField::FLOAT64 ? 8U : 4U) >
                     blob.point_step) {
      throw io_detail::readError(path, kPcd, "x, y and z must be float or double fields");
    }
  }
  const std::size_t count = std::size_t{blob.width} * blob.height;
  if (blob.data.size() < count * blob.point_step) {
    throw io_detail::readError(path, kPcd, "the decoded data is shorter than the header declares");
  }

  builder.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* point = blob.data.data() + i * blob.point_step;
    builder.add(fieldValue(*xyz[0], point), fieldValue(*xyz[1], point), fieldValue(*xyz[2], point));
  }
  ScanData result = builder.finish(path, kPcd, count);
  if (!sensor_origin.head<3>().isZero() ||
      !sensor_orientation.coeffs().isApprox(Eigen::Quaternionf::Identity().coeffs())) {
    result.warnings.push_back("the VIEWPOINT is not the identity; points are kept as stored");
  }
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
