// PLY reader: the header is parsed into elements and properties; binary vertex data is
// decoded straight from the mapped file into the cloud, with a fixed-stride fast path.
#include "engine/io/PlyReader.h"

#include "engine/core/Stopwatch.h"
#include "engine/io/MappedFile.h"
#include "engine/io/ReadSupport.h"

#include <array>
#include <bit>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace towerscan::engine {
namespace {

using io_detail::CloudBuilder;
using io_detail::MappedFile;
using io_detail::TextCursor;

constexpr ScanFormat kPly = ScanFormat::Ply;
constexpr std::size_t kReleaseEvery = std::size_t{1} << 20;  // points between page releases

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };
enum class Encoding { Ascii, LittleEndian, BigEndian };

std::optional<Type> parseType(std::string_view name) {
  if (name == "char" || name == "int8") return Type::I8;
  if (name == "uchar" || name == "uint8") return Type::U8;
  if (name == "short" || name == "int16") return Type::I16;
  if (name == "ushort" || name == "uint16") return Type::U16;
  if (name == "int" || name == "int32") return Type::I32;
  if (name == "uint" || name == "uint32") return Type::U32;
  if (name == "float" || name == "float32") return Type::F32;
  if (name == "double" || name == "float64") return Type::F64;
  return std::nullopt;
}

std::size_t sizeOf(Type type) {
  switch (type) {
    case Type::I8:
    case Type::U8:
      return 1;
    case Type::I16:
    case Type::U16:
      return 2;
    case Type::I32:
    case Type::U32:
    case Type::F32:
      return 4;
    case Type::F64:
      return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::F32;  // the item type for a list
  bool is_list = false;
  Type count_type = Type::U8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  [[nodiscard]] bool hasList() const {
    for (const auto& p : properties) {
      if (p.is_list) return true;
    }
    return false;
  }
  /// Bytes of one record without list items (the whole record when there are no lists).
  [[nodiscard]] std::size_t minBytes() const {
    std::size_t bytes = 0;
    for (const auto& p : properties) bytes += sizeOf(p.is_list ? p.count_type : p.type);
    return bytes;
  }
};

struct Header {
  Encoding encoding = Encoding::Ascii;
  std::vector<Element> elements;
  std::size_t data_offset = 0;
};

Header parseHeader(const std::filesystem::path& path, std::string_view file) {
  Header header;
  std::size_t pos = 0;
  bool has_format = false;
  std::size_t line_no = 0;
  while (true) {
    const std::size_t newline = file.find('\n', pos);
    if (newline == std::string_view::npos) {
      throw io_detail::readError(path, kPly, "the header has no end_header line");
    }
    const std::string_view line = file.substr(pos, newline - pos);
    pos = newline + 1;
    ++line_no;
    const auto w = io_detail::words(line);
    const auto bad = [&](const std::string& why) {
      return io_detail::readError(path, kPly,
                                  "header line " + std::to_string(line_no) + " (\"" +
                                      io_detail::excerpt(line) + "\"): " + why);
    };
    if (line_no == 1) {
      if (w.size() != 1 || w[0] != "ply") throw bad("a PLY file starts with \"ply\"");
      continue;
    }
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") break;
    if (w[0] == "format") {
      if (w.size() < 2) throw bad("no encoding");
      if (w[1] == "ascii") {
        header.encoding = Encoding::Ascii;
      } else if (w[1] == "binary_little_endian") {
        header.encoding = Encoding::LittleEndian;
      } else if (w[1] == "binary_big_endian") {
        header.encoding = Encoding::BigEndian;
      } else {
        throw bad("unknown encoding");
      }
      has_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw bad("expected \"element NAME COUNT\"");
      Element element;
      element.name = std::string(w[1]);
      const auto result = std::from_chars(w[2].data(), w[2].data() + w[2].size(), element.count);
      if (result.ec != std::errc{} || result.ptr != w[2].data() + w[2].size()) {
        throw bad("the count is not a non-negative integer");
      }
      header.elements.push_back(std::move(element));
    } else if (w[0] == "property") {
      if (header.elements.empty()) throw bad("a property before any element");
      Property property;
      if (w.size() == 5 && w[1] == "list") {
        const auto count_type = parseType(w[2]);
        const auto item_type = parseType(w[3]);
        if (!count_type || !item_type) throw bad("unknown type");
        if (*count_type == Type::F32 || *count_type == Type::F64) {
          throw bad("a list count must be an integer type");
        }
        property = {std::string(w[4]), *item_type, true, *count_type};
      } else if (w.size() == 3) {
        const auto type = parseType(w[1]);
        if (!type) throw bad("unknown type");
        property = {std::string(w[2]), *type, false, Type::U8};
      } else {
        throw bad("expected \"property TYPE NAME\" or \"property list TYPE TYPE NAME\"");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      throw bad("unknown header keyword");
    }
  }
  if (!has_format) throw io_detail::readError(path, kPly, "the header has no format line");
  header.data_offset = pos;
  return header;
}

template <typename T, bool Swap>
T load(const char* p) {
  T value;
  std::memcpy(&value, p, sizeof value);
  if constexpr (Swap && sizeof(T) == 2) {
    value = std::bit_cast<T>(__builtin_bswap16(std::bit_cast<std::uint16_t>(value)));
  } else if constexpr (Swap && sizeof(T) == 4) {
    value = std::bit_cast<T>(__builtin_bswap32(std::bit_cast<std::uint32_t>(value)));
  } else if constexpr (Swap && sizeof(T) == 8) {
    value = std::bit_cast<T>(__builtin_bswap64(std::bit_cast<std::uint64_t>(value)));
  }
  return value;
}

template <bool Swap>
double loadAny(Type type, const char* p) {
  switch (type) {
    case Type::I8:
      return load<std::int8_t, Swap>(p);
    case Type::U8:
      return load<std::uint8_t, Swap>(p);
    case Type::I16:
      return load<std::int16_t, Swap>(p);
    case Type::U16:
      return load<std::uint16_t, Swap>(p);
    case Type::I32:
      return load<std::int32_t, Swap>(p);
    case Type::U32:
      return load<std::uint32_t, Swap>(p);
    case Type::F32:
      return load<float, Swap>(p);
    case Type::F64:
      return load<double, Swap>(p);
  }
  return 0.0;
}

/// x, y, z of the vertex element.
struct Xyz {
  std::array<std::size_t, 3> index{};   // property index
  std::array<std::size_t, 3> offset{};  // byte offset in a fixed-size record
  std::array<Type, 3> type{};
};

Xyz findXyz(const std::filesystem::path& path, const Element& vertex) {
  Xyz xyz;
  const std::array<std::string_view, 3> names = {"x", "y", "z"};
  for (std::size_t axis = 0; axis < 3; ++axis) {
    bool found = false;
    std::size_t offset = 0;
    for (std::size_t i = 0; i < vertex.properties.size(); ++i) {
      const Property& p = vertex.properties[i];
      if (p.name == names[axis] && !p.is_list) {
        xyz.index[axis] = i;
        xyz.offset[axis] = offset;
        xyz.type[axis] = p.type;
        found = true;
        break;
      }
      offset += sizeOf(p.is_list ? p.count_type : p.type);
    }
    if (!found) {
      throw io_detail::readError(
          path, kPly, "the vertex element has no scalar property " + std::string(names[axis]));
    }
  }
  return xyz;
}

template <typename T, bool Swap>
void readFixedVertices(const char* data, std::size_t count, std::size_t stride, const Xyz& xyz,
                       CloudBuilder& builder, MappedFile& file) {
  for (std::size_t i = 0; i < count; ++i) {
    const char* record = data + i * stride;
    builder.add(static_cast<double>(load<T, Swap>(record + xyz.offset[0])),
                static_cast<double>(load<T, Swap>(record + xyz.offset[1])),
                static_cast<double>(load<T, Swap>(record + xyz.offset[2])));
    if (i % kReleaseEvery == kReleaseEvery - 1) {
      file.releaseBefore(static_cast<std::size_t>(record - file.data()));
    }
  }
}

template <bool Swap>
void readFixedVerticesAnyType(const char* data, std::size_t count, std::size_t stride,
                              const Xyz& xyz, CloudBuilder& builder) {
  for (std::size_t i = 0; i < count; ++i) {
    const char* record = data + i * stride;
    builder.add(loadAny<Swap>(xyz.type[0], record + xyz.offset[0]),
                loadAny<Swap>(xyz.type[1], record + xyz.offset[1]),
                loadAny<Swap>(xyz.type[2], record + xyz.offset[2]));
  }
}

/// Reads binary records that hold lists, one at a time. Collects x, y, z when `xyz` is given.
template <bool Swap>
std::size_t walkRecords(const std::filesystem::path& path, std::string_view file, std::size_t pos,
                        const Element& element, const Xyz* xyz, CloudBuilder* builder) {
  for (std::uint64_t r = 0; r < element.count; ++r) {
    std::array<double, 3> point{};
    for (std::size_t i = 0; i < element.properties.size(); ++i) {
      const Property& p = element.properties[i];
      const std::size_t head = sizeOf(p.is_list ? p.count_type : p.type);
      if (file.size() - pos < head) {
        throw io_detail::readError(path, kPly,
                                   "truncated data in element '" + element.name + "' record " +
                                       std::to_string(r) + " of " + std::to_string(element.count));
      }
      if (p.is_list) {
        const double items = loadAny<Swap>(p.count_type, file.data() + pos);
        pos += head;
        if (items < 0 ||
            items * static_cast<double>(sizeOf(p.type)) > static_cast<double>(file.size() - pos)) {
          throw io_detail::readError(path, kPly,
                                     "truncated data: a list in element '" + element.name +
                                         "' record " + std::to_string(r) + " runs past the end");
        }
        pos += static_cast<std::size_t>(items) * sizeOf(p.type);
      } else {
        if (xyz != nullptr) {
          for (std::size_t axis = 0; axis < 3; ++axis) {
            if (xyz->index[axis] == i) point[axis] = loadAny<Swap>(p.type, file.data() + pos);
          }
        }
        pos += head;
      }
    }
    if (builder != nullptr) builder->add(point[0], point[1], point[2]);
  }
  return pos;
}

std::string truncatedMessage(const Element& element, std::size_t need, std::size_t have) {
  return "truncated data: the header declares " + std::to_string(element.count) + " '" +
         element.name + "' records needing " + std::to_string(need) + " bytes, but only " +
         std::to_string(have) + " bytes are left";
}

template <bool Swap>
std::size_t readBinary(const std::filesystem::path& path, MappedFile& file, const Header& header,
                       std::size_t vertex_index, CloudBuilder& builder,
                       std::vector<std::string>& warnings) {
  const std::string_view data = file.view();
  std::size_t pos = header.data_offset;
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const Element& element = header.elements[e];
    const std::size_t left = data.size() - pos;
    // Refuse counts the file cannot hold before allocating or walking anything.
    const std::size_t min_bytes = element.minBytes();
    if (min_bytes > 0 && element.count > left / min_bytes) {
      throw io_detail::readError(
          path, kPly,
          truncatedMessage(element,
                           element.count > std::numeric_limits<std::size_t>::max() / min_bytes
                               ? std::numeric_limits<std::size_t>::max()
                               : element.count * min_bytes,
                           left));
    }
    const bool is_vertex = e == vertex_index;
    if (e > vertex_index && element.hasList()) {
      return pos;  // faces and the like: not needed, and their size is only known by walking
    }
    if (element.hasList()) {
      if (is_vertex) {
        const Xyz xyz = findXyz(path, element);
        builder.reserve(element.count);
        pos = walkRecords<Swap>(path, data, pos, element, &xyz, &builder);
      } else {
        pos = walkRecords<Swap>(path, data, pos, element, nullptr, nullptr);
      }
      continue;
    }
    const std::size_t bytes = element.count * min_bytes;
    if (is_vertex) {
      const Xyz xyz = findXyz(path, element);
      builder.reserve(element.count);
      const char* records = data.data() + pos;
      const bool all_float =
          xyz.type[0] == Type::F32 && xyz.type[1] == Type::F32 && xyz.type[2] == Type::F32;
      const bool all_double =
          xyz.type[0] == Type::F64 && xyz.type[1] == Type::F64 && xyz.type[2] == Type::F64;
      if (all_float) {
        readFixedVertices<float, Swap>(records, element.count, min_bytes, xyz, builder, file);
      } else if (all_double) {
        readFixedVertices<double, Swap>(records, element.count, min_bytes, xyz, builder, file);
      } else {
        readFixedVerticesAnyType<Swap>(records, element.count, min_bytes, xyz, builder);
      }
    }
    pos += bytes;
  }
  if (pos < data.size()) {
    warnings.push_back(std::to_string(data.size() - pos) +
                       " bytes after the last element declared in the header were ignored");
  }
  return pos;
}

void readAscii(const std::filesystem::path& path, MappedFile& file, const Header& header,
               std::size_t vertex_index, CloudBuilder& builder) {
  const std::string_view data = file.view();
  TextCursor cursor(data.data(), data.data() + header.data_offset, data.data() + data.size());
  for (std::size_t e = 0; e < vertex_index; ++e) {
    for (std::uint64_t r = 0; r < header.elements[e].count; ++r) {
      cursor.skipBlankLines();
      if (cursor.atEnd()) {
        throw io_detail::readError(path, kPly,
                                   "truncated data: element '" + header.elements[e].name +
                                       "' ends after " + std::to_string(r) + " of " +
                                       std::to_string(header.elements[e].count) + " records");
      }
      cursor.nextLine();
    }
  }
  const Element& vertex = header.elements[vertex_index];
  const Xyz xyz = findXyz(path, vertex);
  const std::size_t left = data.size() - header.data_offset;
  // Each value takes at least a digit and a separator.
  if (vertex.count > left / (2 * vertex.properties.size())) {
    throw io_detail::readError(path, kPly,
                               "the header declares " + std::to_string(vertex.count) +
                                   " vertices, more than the " + std::to_string(left) +
                                   " bytes of data could hold");
  }
  builder.reserve(vertex.count);
  const auto lineError = [&](const std::string& why) {
    return io_detail::readError(path, kPly,
                                "line " + std::to_string(cursor.lineNumber()) + ": " + why);
  };
  for (std::uint64_t r = 0; r < vertex.count; ++r) {
    cursor.skipBlankLines();
    if (cursor.atEnd()) {
      throw io_detail::readError(path, kPly,
                                 "truncated data: " + std::to_string(r) + " of " +
                                     std::to_string(vertex.count) + " vertices");
    }
    std::array<double, 3> point{};
    for (std::size_t i = 0; i < vertex.properties.size(); ++i) {
      const Property& p = vertex.properties[i];
      if (cursor.atLineEnd()) {
        throw lineError("vertex " + std::to_string(r) + " has fewer than " +
                        std::to_string(vertex.properties.size()) + " values");
      }
      if (p.is_list) {
        const auto items = cursor.integer();
        if (!items) throw lineError("a list count is not an integer");
        for (std::uint64_t k = 0; k < *items; ++k) {
          if (cursor.atLineEnd()) throw lineError("a list is shorter than its count");
          cursor.skipField();
        }
        continue;
      }
      const bool wanted = i == xyz.index[0] || i == xyz.index[1] || i == xyz.index[2];
      if (!wanted) {
        cursor.skipField();
        continue;
      }
      const auto value = cursor.number();
      if (!value) {
        throw lineError("non-numeric value \"" + io_detail::excerpt(cursor.restOfLine(), 20) +
                        "\" for " + p.name);
      }
      for (std::size_t axis = 0; axis < 3; ++axis) {
        if (xyz.index[axis] == i) point[axis] = *value;
      }
    }
    builder.add(point[0], point[1], point[2]);
    cursor.nextLine();
  }
}

}  // namespace

ScanData readPly(const std::filesystem::path& path, const ReadParams& params) {
  const Stopwatch stopwatch;
  MappedFile file(path, "io.ply");
  const Header header = parseHeader(path, file.view());
  std::size_t vertex_index = header.elements.size();
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    if (header.elements[e].name == "vertex") vertex_index = e;
  }
  if (vertex_index == header.elements.size()) {
    throw io_detail::readError(path, kPly, "the header declares no vertex element");
  }
  const std::size_t declared = header.elements[vertex_index].count;
  if (declared == 0) throw io_detail::readError(path, kPly, "the header declares 0 vertices");

  CloudBuilder builder(params.units.value_or(Units::Millimetres), &params.progress);
  std::vector<std::string> warnings;
  constexpr bool kLittleHost = std::endian::native == std::endian::little;
  switch (header.encoding) {
    case Encoding::Ascii:
      readAscii(path, file, header, vertex_index, builder);
      break;
    case Encoding::LittleEndian:
      readBinary<!kLittleHost>(path, file, header, vertex_index, builder, warnings);
      break;
    case Encoding::BigEndian:
      readBinary<kLittleHost>(path, file, header, vertex_index, builder, warnings);
      break;
  }
  ScanData result = builder.finish(path, kPly, declared);
  result.warnings.insert(result.warnings.end(), warnings.begin(), warnings.end());
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
