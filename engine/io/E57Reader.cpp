// ASTM E2807-11 (E57) reader, hand-written: Debian 12 packages no E57 library (apt-cache search
// e57 finds nothing; libE57Format is not packaged). What it reads: the 1024-byte pages with
// their big-endian CRC-32C, the 48-byte file header, the XML tree (parsed by the small parser
// of E57Xml.h: elements, attributes, text, CDATA, comments, the five entities and character
// references), data3D scans with their pose (rotation quaternion w x y z, then translation:
// p = R p_local + t), and the compressedVector binary sections (a 32-byte section header, then
// data packets of bit-packed bytestreams, one per prototype field, least significant bit first,
// values continuing across packets; index and empty packets skipped). Integer fields take
// ceil(log2(max - min + 1)) bits; ScaledInteger = (raw + min) * scale + offset. Spherical
// coordinates give x = r cos(el) cos(az), y = r cos(el) sin(az), z = r sin(el).
#include "engine/io/E57Reader.h"

#include "engine/core/Stopwatch.h"
#include "engine/io/E57Format.h"
#include "engine/io/E57Xml.h"
#include "engine/io/MappedFile.h"
#include "engine/io/ReadSupport.h"

#include <Eigen/Geometry>

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::engine {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the E57 reader assumes a little-endian host");

using namespace e57_detail;

constexpr ScanFormat kE57 = ScanFormat::E57;
constexpr std::uint64_t kReleaseEvery = std::uint64_t{8} << 20;  // bytes between page releases

template <typename T>
T load(const char* bytes) {
  T value;
  std::memcpy(&value, bytes, sizeof value);
  return value;
}

// ---- pages ----

/// The file as its logical byte sequence; each page's CRC is checked when first read.
class PagedFile {
 public:
  explicit PagedFile(const std::filesystem::path& path) : path_(path), file_(path, "io.e57") {
    const std::string_view data = file_.view();
    if (data.size() < 8 || data.substr(0, 8) != "ASTM-E57") {
      throw io_detail::readError(path_, kE57,
                                 "not an E57 file (no \"ASTM-E57\" signature; it starts with \"" +
                                     io_detail::excerpt(data, 8) + "\")");
    }
    if (data.size() < kFileHeaderBytes) {
      throw io_detail::readError(path_, kE57, "truncated file: shorter than its 48-byte header");
    }
    const auto major = load<std::uint32_t>(data.data() + 8);
    const auto length = load<std::uint64_t>(data.data() + 16);
    xml_offset_ = load<std::uint64_t>(data.data() + 24);
    xml_length_ = load<std::uint64_t>(data.data() + 32);
    const auto page_size = load<std::uint64_t>(data.data() + 40);
    if (major != 1) {
      throw io_detail::readError(path_, kE57,
                                 "E57 version " + std::to_string(major) + " is not supported",
                                 ErrorKind::Unsupported);
    }
    if (page_size != kPageBytes) {
      throw io_detail::readError(path_, kE57,
                                 "the header gives a page size of " + std::to_string(page_size) +
                                     " bytes; E57 pages are 1024 bytes");
    }
    if (data.size() != length || length % kPageBytes != 0) {
      throw io_detail::readError(path_, kE57,
                                 "truncated or padded file: the header says " +
                                     std::to_string(length) + " bytes, the file has " +
                                     std::to_string(data.size()));
    }
    pages_ = length / kPageBytes;
    checked_.assign(pages_, false);
    verify(0);  // the header just read
  }

  [[nodiscard]] std::uint64_t logicalSize() const { return pages_ * kPageDataBytes; }
  [[nodiscard]] std::uint64_t xmlOffset() const { return xml_offset_; }
  [[nodiscard]] std::uint64_t xmlLength() const { return xml_length_; }

  /// The logical offset of a physical one; throws if it points into a checksum.
  [[nodiscard]] std::uint64_t logical(std::uint64_t physical, const char* what) const {
    if (physical % kPageBytes >= kPageDataBytes || physical >= pages_ * kPageBytes) {
      throw io_detail::readError(path_, kE57,
                                 std::string(what) + " at byte " + std::to_string(physical) +
                                     " lies outside the page data of the file");
    }
    return physicalToLogical(physical);
  }

  /// Copies `size` logical bytes from `offset` into `out`.
  void read(std::uint64_t offset, std::size_t size, char* out, const char* what) {
    if (offset > logicalSize() || size > logicalSize() - offset) {
      throw io_detail::readError(path_, kE57,
                                 std::string("truncated file: ") + what + " runs past its end");
    }
    while (size > 0) {
      const std::uint64_t page = offset / kPageDataBytes;
      const std::uint64_t in_page = offset % kPageDataBytes;
      const std::size_t take =
          static_cast<std::size_t>(std::min<std::uint64_t>(size, kPageDataBytes - in_page));
      if (!checked_[page]) verify(page);
      std::memcpy(out, file_.data() + page * kPageBytes + in_page, take);
      out += take;
      offset += take;
      size -= take;
    }
  }

  void releaseBefore(std::uint64_t logical_offset) {
    file_.releaseBefore(logicalToPhysical(logical_offset));
  }

 private:
  void verify(std::uint64_t page) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(file_.data() + page * kPageBytes);
    const std::uint32_t stored = __builtin_bswap32(load<std::uint32_t>(
        reinterpret_cast<const char*>(bytes) + kPageDataBytes));  // stored big-endian
    if (crc32c(bytes, kPageDataBytes) != stored) {
      throw io_detail::readError(path_, kE57,
                                 "page " + std::to_string(page) + " (bytes " +
                                     std::to_string(page * kPageBytes) + "-" +
                                     std::to_string((page + 1) * kPageBytes - 1) +
                                     ") fails its CRC-32C check: the file is corrupt");
    }
    checked_[page] = true;
  }

  const std::filesystem::path& path_;
  io_detail::MappedFile file_;
  std::uint64_t pages_ = 0;
  std::uint64_t xml_offset_ = 0;
  std::uint64_t xml_length_ = 0;
  std::vector<bool> checked_;
};

// ---- the E57 tree ----

enum class Role {
  Other,
  X,
  Y,
  Z,
  Range,
  Azimuth,
  Elevation,
  CartesianInvalid,
  SphericalInvalid,
  kCount
};
constexpr std::size_t kRoles = static_cast<std::size_t>(Role::kCount);

Role roleOf(std::string_view name) {
  static constexpr std::array<std::pair<std::string_view, Role>, 8> kNames = {{
      {"cartesianX", Role::X},
      {"cartesianY", Role::Y},
      {"cartesianZ", Role::Z},
      {"sphericalRange", Role::Range},
      {"sphericalAzimuth", Role::Azimuth},
      {"sphericalElevation", Role::Elevation},
      {"cartesianInvalidState", Role::CartesianInvalid},
      {"sphericalInvalidState", Role::SphericalInvalid},
  }};
  for (const auto& [n, role] : kNames) {
    if (n == name) return role;
  }
  return Role::Other;
}

enum class Kind { Integer, Scaled, Float32, Float64 };

/// One prototype field: its own bytestream.
struct Field {
  std::string name;
  Role role = Role::Other;
  Kind kind = Kind::Integer;
  unsigned bits = 0;
  std::int64_t minimum = 0;
  double scale = 1.0;
  double offset = 0.0;
};

/// The unconsumed bits of one field's bytestream, carried from packet to packet.
class BitStream {
 public:
  [[nodiscard]] std::uint64_t availableBits() const { return size_ * 8 - bit_; }

  void append(const char* data, std::size_t n) {
    const std::size_t consumed = bit_ / 8;
    bytes_.erase(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(consumed));
    size_ -= consumed;
    bit_ -= consumed * 8;
    bytes_.resize(size_);
    bytes_.insert(bytes_.end(), data, data + n);
    size_ += n;
    bytes_.resize(size_ + kPadding, 0);  // lets take() load 9 bytes without a bounds check
  }
  /// The next `bits` (1-64) bits, least significant first; availableBits() must allow it.
  std::uint64_t take(unsigned bits) {
    const std::size_t byte = bit_ / 8;
    const unsigned shift = static_cast<unsigned>(bit_ % 8);
    std::uint64_t value = load<std::uint64_t>(bytes_.data() + byte) >> shift;
    if (shift + bits > 64)
      value |= std::uint64_t{static_cast<unsigned char>(bytes_[byte + 8])} << (64 - shift);
    bit_ += bits;
    return bits == 64 ? value : value & ((std::uint64_t{1} << bits) - 1);
  }
  void skip(std::uint64_t bits) { bit_ += bits; }

 private:
  static constexpr std::size_t kPadding = 9;
  std::vector<char> bytes_;
  std::size_t size_ = 0;
  std::uint64_t bit_ = 0;
};

/// A scan's fields, pose and section, checked before any point is allocated.
struct ScanPlan {
  std::vector<Field> fields;
  std::array<int, kRoles> column{};
  bool cartesian = true;
  Role invalid_role = Role::CartesianInvalid;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::uint64_t count = 0;
  std::uint64_t first_packet = 0;
  std::uint64_t section_end = 0;
};

class E57Decoder {
 public:
  E57Decoder(const std::filesystem::path& path, PagedFile& file)
      : path_(path), file_(file), builder_(Units::Metres) {}

  [[nodiscard]] Error error(const std::string& why) const {
    return io_detail::readError(path_, kE57, why);
  }
  [[nodiscard]] Error badXml(const std::string& why) const {
    return error("bad XML section: " + why);
  }

  ScanData read() {
    const XmlNode root = parseXml();
    if (root.name != "e57Root")
      badXmlThrow("the root element is <" + root.name + ">, not <e57Root>");
    const XmlNode* data3d = root.child("data3D");
    if (data3d == nullptr || data3d->children.empty()) {
      throw error("the file holds no data3D scan");
    }
    const std::vector<XmlNode>& scans = data3d->children;
    if (scans.size() > std::size_t{std::numeric_limits<std::uint16_t>::max()} + 1) {
      throw error("more scans than supported (65536)");
    }
    multi_ = scans.size() > 1;
    std::vector<ScanPlan> plans;
    for (std::size_t s = 0; s < scans.size(); ++s) {
      const XmlNode* points = scans[s].child("points");
      if (points == nullptr || points->type() != "CompressedVector") {
        badXmlThrow("scan " + std::to_string(s) + " has no <points> compressedVector");
      }
      plans.push_back(plan(scans[s], *points, s));
      header_points_ += plans.back().count;
    }
    builder_.reserve(static_cast<std::size_t>(header_points_));
    if (multi_) station_.reserve(static_cast<std::size_t>(header_points_));
    for (std::size_t s = 0; s < scans.size(); ++s) decode(plans[s], s);
    if (builder_.size() == 0 && direction_only_ + invalid_ == header_points_ &&
        header_points_ > 0) {
      throw error("all " + std::to_string(header_points_) +
                  " points are marked invalid by their invalid-state field");
    }

    ScanData result = builder_.finish(path_, kE57, header_points_);
    result.stations = scans.size();
    // A scan's points are in its scanner's frame, so the pose's translation is the scanner.
    for (const ScanPlan& p : plans) {
      result.station_origins_mm.push_back(p.pose.translation() * unitScaleMm(Units::Metres));
    }
    if (multi_) result.cloud.station = std::move(station_);
    if (direction_only_ > 0 || invalid_ > 0) {
      result.warnings.push_back("skipped " + std::to_string(direction_only_ + invalid_) + " of " +
                                std::to_string(header_points_) +
                                " points marked invalid by their invalid-state field (" +
                                std::to_string(direction_only_) + " direction only, " +
                                std::to_string(invalid_) + " invalid)");
    }
    for (std::string& w : warnings_) result.warnings.push_back(std::move(w));
    return result;
  }

 private:
  [[noreturn]] void badXmlThrow(const std::string& why) const { throw badXml(why); }

  XmlNode parseXml() {
    const std::uint64_t start = file_.logical(file_.xmlOffset(), "the XML section");
    if (file_.xmlLength() == 0 || file_.xmlLength() > file_.logicalSize()) {
      throw error("truncated file: the XML section of " + std::to_string(file_.xmlLength()) +
                  " bytes does not fit");
    }
    std::string xml(static_cast<std::size_t>(file_.xmlLength()), '\0');
    file_.read(start, xml.size(), xml.data(), "the XML section");
    try {
      return parseXmlDocument(xml);
    } catch (const XmlError& e) {
      throw badXml(e.why + " (byte " + std::to_string(e.offset) + " of the XML)");
    }
  }

  static std::string_view trimmed(std::string_view text) {
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (first == std::string_view::npos) return {};
    const std::size_t last = text.find_last_not_of(" \t\r\n");
    return text.substr(first, last - first + 1);
  }

  std::int64_t parseInteger(std::string_view text, const std::string& what) const {
    text = trimmed(text);
    if (text.empty()) return 0;  // E57's default for an Integer without content
    if (text.front() == '+') text.remove_prefix(1);
    std::int64_t value = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || ptr != text.data() + text.size()) {
      badXmlThrow(what + " is \"" + io_detail::excerpt(text) + "\", not an integer");
    }
    return value;
  }
  double parseDouble(std::string_view text, const std::string& what) const {
    text = trimmed(text);
    if (text.empty()) return 0.0;
    if (text.front() == '+') text.remove_prefix(1);
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || ptr != text.data() + text.size() || !std::isfinite(value)) {
      badXmlThrow(what + " is \"" + io_detail::excerpt(text) + "\", not a finite number");
    }
    return value;
  }
  std::uint64_t integerAttribute(const XmlNode& node, const char* name) const {
    const std::string* value = node.attribute(name);
    const std::string what = "<" + node.name + "> attribute " + name;
    if (value == nullptr) badXmlThrow(what + " is missing");
    const std::int64_t v = parseInteger(*value, what);
    if (v < 0) badXmlThrow(what + " is negative");
    return static_cast<std::uint64_t>(v);
  }
  double doubleAttribute(const XmlNode& node, const char* name, double fallback) const {
    const std::string* value = node.attribute(name);
    return value == nullptr ? fallback
                            : parseDouble(*value, "<" + node.name + "> attribute " + name);
  }
  /// The value of a Float, Integer or ScaledInteger element; `fallback` when it is absent.
  double number(const XmlNode* node, double fallback) const {
    if (node == nullptr) return fallback;
    const std::string what = "<" + node->name + ">";
    if (node->type() == "Integer") return static_cast<double>(parseInteger(node->text, what));
    if (node->type() == "ScaledInteger") {
      return static_cast<double>(parseInteger(node->text, what)) *
                 doubleAttribute(*node, "scale", 1.0) +
             doubleAttribute(*node, "offset", 0.0);
    }
    if (node->type() == "Float") return parseDouble(node->text, what);
    badXmlThrow(what + " has type \"" + std::string(node->type()) + "\", not a number");
  }

  /// The prototype's terminal fields in bytestream order (nested structures flattened).
  void collectFields(const XmlNode& node, bool top, std::size_t scan, std::vector<Field>& out) {
    for (const XmlNode& c : node.children) {
      const std::string_view type = c.type();
      if (type == "Structure") {
        collectFields(c, false, scan, out);
        continue;
      }
      Field field;
      field.name = c.name;
      field.role = top ? roleOf(c.name) : Role::Other;
      if (type == "Integer" || type == "ScaledInteger") {
        const std::string* lo = c.attribute("minimum");
        const std::string* hi = c.attribute("maximum");
        const std::string what = "<" + c.name + "> ";
        field.minimum = lo == nullptr ? std::numeric_limits<std::int64_t>::min()
                                      : parseInteger(*lo, what + "minimum");
        const std::int64_t maximum = hi == nullptr ? std::numeric_limits<std::int64_t>::max()
                                                   : parseInteger(*hi, what + "maximum");
        if (maximum < field.minimum) badXmlThrow(what + "has maximum < minimum");
        field.bits = integerBits(field.minimum, maximum);
        if (type == "ScaledInteger") {
          field.kind = Kind::Scaled;
          field.scale = doubleAttribute(c, "scale", 1.0);
          field.offset = doubleAttribute(c, "offset", 0.0);
        }
      } else if (type == "Float") {
        const std::string* precision = c.attribute("precision");
        const bool single = precision != nullptr && *precision == "single";
        field.kind = single ? Kind::Float32 : Kind::Float64;
        field.bits = single ? 32 : 64;
      } else {
        throw io_detail::readError(path_, kE57,
                                   "scan " + std::to_string(scan) + ": prototype field <" + c.name +
                                       "> of type \"" + std::string(type) + "\" is not supported",
                                   ErrorKind::Unsupported);
      }
      out.push_back(std::move(field));
    }
  }

  Eigen::Isometry3d poseOf(const XmlNode& scan, std::size_t s) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    const XmlNode* node = scan.child("pose");
    if (node == nullptr) return pose;
    if (const XmlNode* r = node->child("rotation")) {
      Eigen::Quaterniond q(number(r->child("w"), 1.0), number(r->child("x"), 0.0),
                           number(r->child("y"), 0.0), number(r->child("z"), 0.0));
      const double norm = q.norm();
      if (!(norm > 1e-9)) throw error("scan " + std::to_string(s) + ": its pose rotation is zero");
      if (std::abs(norm - 1.0) > 1e-6) {
        warnings_.push_back("scan " + std::to_string(s) + ": pose quaternion of norm " +
                            std::to_string(norm) + " normalised");
      }
      pose.linear() = q.normalized().toRotationMatrix();
    }
    if (const XmlNode* t = node->child("translation")) {
      pose.translation() = Eigen::Vector3d(number(t->child("x"), 0.0), number(t->child("y"), 0.0),
                                           number(t->child("z"), 0.0));
    }
    return pose;
  }

  ScanPlan plan(const XmlNode& scan, const XmlNode& points, std::size_t s) {
    const std::string label = "scan " + std::to_string(s);
    ScanPlan plan;
    const std::uint64_t count = integerAttribute(points, "recordCount");
    const XmlNode* prototype = points.child("prototype");
    if (prototype == nullptr) badXmlThrow(label + " has no <prototype>");
    if (const XmlNode* codecs = points.child("codecs")) {
      for (const XmlNode& codec : codecs->children) {
        if (codec.child("bitPackCodec") == nullptr) {
          throw io_detail::readError(path_, kE57, label + " uses a codec other than bit-packing",
                                     ErrorKind::Unsupported);
        }
      }
    }
    std::vector<Field>& fields = plan.fields;
    collectFields(*prototype, true, s, fields);
    std::array<int, kRoles>& column = plan.column;
    column.fill(-1);
    for (std::size_t f = 0; f < fields.size(); ++f) {
      if (fields[f].role != Role::Other)
        column[static_cast<std::size_t>(fields[f].role)] = static_cast<int>(f);
    }
    const auto has = [&](Role r) { return column[static_cast<std::size_t>(r)] >= 0; };
    plan.cartesian = has(Role::X) && has(Role::Y) && has(Role::Z);
    if (!plan.cartesian && !(has(Role::Range) && has(Role::Azimuth) && has(Role::Elevation))) {
      throw error(label +
                  " has neither cartesianX/Y/Z nor sphericalRange/Azimuth/Elevation fields");
    }
    plan.invalid_role = plan.cartesian ? Role::CartesianInvalid : Role::SphericalInvalid;
    plan.pose = poseOf(scan, s);

    const std::uint64_t section =
        file_.logical(integerAttribute(points, "fileOffset"), "the binary section of a scan");
    std::array<char, kSectionHeaderBytes> header{};
    file_.read(section, header.size(), header.data(), "a binary section header");
    const auto section_length = load<std::uint64_t>(header.data() + 8);
    if (header[0] != 1 || section_length < kSectionHeaderBytes) {
      throw error(label + ": no compressedVector section at its fileOffset");
    }
    if (section_length > file_.logicalSize() - section) {
      throw error("truncated file: " + label + "'s section of " + std::to_string(section_length) +
                  " bytes runs past its end");
    }
    plan.section_end = section + section_length;
    std::uint64_t bits_per_record = 0;
    for (const Field& f : fields) bits_per_record += f.bits;
    if (bits_per_record == 0) throw error(label + ": its prototype stores no bits");
    if (count > section_length * 8 / bits_per_record) {
      throw error(label + ": recordCount " + std::to_string(count) +
                  " is more than its section of " + std::to_string(section_length) +
                  " bytes could hold");
    }
    plan.count = count;
    if (count == 0) return plan;
    plan.first_packet =
        file_.logical(load<std::uint64_t>(header.data() + 16), "the first data packet");
    if (plan.first_packet < section + kSectionHeaderBytes || plan.first_packet > plan.section_end) {
      throw error(label + ": its first data packet lies outside its section");
    }
    return plan;
  }

  void decode(const ScanPlan& plan, std::size_t s) {
    const std::string label = "scan " + std::to_string(s);
    const std::vector<Field>& fields = plan.fields;
    const std::uint64_t count = plan.count;
    const std::uint64_t section_end = plan.section_end;
    std::uint64_t offset = plan.first_packet;
    std::vector<BitStream> streams(fields.size());
    std::array<std::vector<double>, kRoles> values;
    std::vector<char> packet;
    std::uint64_t done = 0;
    std::uint64_t released = offset;
    while (done < count) {
      const std::string where = label + ", packet at logical byte " + std::to_string(offset);
      if (section_end - offset < 4) {
        throw error("truncated data: " + label + " ends after " + std::to_string(done) + " of " +
                    std::to_string(count) + " records");
      }
      std::array<char, 4> head{};
      file_.read(offset, head.size(), head.data(), "a packet header");
      const auto type = static_cast<unsigned char>(head[0]);
      const std::uint64_t length = std::uint64_t{load<std::uint16_t>(head.data() + 2)} + 1;
      if (length > section_end - offset) {
        throw error("truncated data: " + where + " runs past the end of its section");
      }
      if (type == 1) {
        packet.resize(static_cast<std::size_t>(length));
        file_.read(offset, packet.size(), packet.data(), "a data packet");
        decodePacket(packet, fields, streams, where);
        const std::uint64_t n = decodable(fields, streams, count - done);
        decodeRecords(plan, streams, n, values, s);
        done += n;
      } else if (type != 0 && type != 2) {  // 0 index, 2 empty: nothing for us
        throw error(where + " has the unknown type " + std::to_string(type));
      }
      offset += length;
      if (offset - released > kReleaseEvery) {
        file_.releaseBefore(offset);
        released = offset;
      }
    }
  }

  void decodePacket(const std::vector<char>& packet, const std::vector<Field>& fields,
                    std::vector<BitStream>& streams, const std::string& where) const {
    if (packet.size() < kDataPacketHeaderBytes) throw error(where + " is shorter than its header");
    const std::size_t n = load<std::uint16_t>(packet.data() + 4);
    if (n != fields.size()) {
      throw error(where + " has " + std::to_string(n) + " bytestreams for a prototype of " +
                  std::to_string(fields.size()) + " fields");
    }
    std::size_t at = kDataPacketHeaderBytes + 2 * n;
    if (at > packet.size()) throw error(where + " is too short for its bytestream lengths");
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t length =
          load<std::uint16_t>(packet.data() + kDataPacketHeaderBytes + 2 * i);
      if (length > packet.size() - at) {
        throw error(where + ": its bytestream buffers run past the packet's end");
      }
      streams[i].append(packet.data() + at, length);
      at += length;
    }
  }

  /// Records that every stream holds in full, at most `left`.
  static std::uint64_t decodable(const std::vector<Field>& fields,
                                 const std::vector<BitStream>& streams, std::uint64_t left) {
    for (std::size_t f = 0; f < fields.size(); ++f) {
      if (fields[f].bits > 0) left = std::min(left, streams[f].availableBits() / fields[f].bits);
    }
    return left;
  }

  void decodeRecords(const ScanPlan& plan, std::vector<BitStream>& streams, std::uint64_t n,
                     std::array<std::vector<double>, kRoles>& values, std::size_t s) {
    const std::vector<Field>& fields = plan.fields;
    const bool cartesian = plan.cartesian;
    const Role invalid_role = plan.invalid_role;
    const auto count = static_cast<std::size_t>(n);
    for (std::size_t f = 0; f < fields.size(); ++f) {
      const Field& field = fields[f];
      if (field.role == Role::Other) {
        streams[f].skip(n * field.bits);
        continue;
      }
      std::vector<double>& out = values[static_cast<std::size_t>(field.role)];
      out.resize(count);
      for (std::size_t i = 0; i < count; ++i) {
        const std::uint64_t raw = field.bits > 0 ? streams[f].take(field.bits) : 0;
        switch (field.kind) {
          case Kind::Integer:
          case Kind::Scaled: {
            const auto v =
                static_cast<std::int64_t>(raw + static_cast<std::uint64_t>(field.minimum));
            out[i] = field.kind == Kind::Integer
                         ? static_cast<double>(v)
                         : static_cast<double>(v) * field.scale + field.offset;
            break;
          }
          case Kind::Float32:
            out[i] = std::bit_cast<float>(static_cast<std::uint32_t>(raw));
            break;
          case Kind::Float64:
            out[i] = std::bit_cast<double>(raw);
            break;
        }
      }
    }
    const auto col = [&](Role r) -> const std::vector<double>& {
      return values[static_cast<std::size_t>(r)];
    };
    const bool has_state = plan.column[static_cast<std::size_t>(invalid_role)] >= 0;
    const std::vector<double>& a = col(cartesian ? Role::X : Role::Range);
    const std::vector<double>& b = col(cartesian ? Role::Y : Role::Azimuth);
    const std::vector<double>& c = col(cartesian ? Role::Z : Role::Elevation);
    const std::vector<double>& state = col(invalid_role);
    for (std::size_t i = 0; i < count; ++i) {
      if (has_state && state[i] != 0.0) {
        ++(state[i] == 1.0 ? direction_only_ : invalid_);
        continue;
      }
      Eigen::Vector3d local(a[i], b[i], c[i]);
      if (!cartesian) {
        const double horizontal = a[i] * std::cos(c[i]);
        local = {horizontal * std::cos(b[i]), horizontal * std::sin(b[i]), a[i] * std::sin(c[i])};
      }
      const Eigen::Vector3d p = plan.pose * local;
      const std::size_t before = builder_.size();
      builder_.add(p.x(), p.y(), p.z());
      if (multi_ && builder_.size() > before) station_.push_back(static_cast<std::uint16_t>(s));
    }
  }

  const std::filesystem::path& path_;
  PagedFile& file_;
  io_detail::CloudBuilder builder_;
  std::vector<std::uint16_t> station_;
  std::vector<std::string> warnings_;
  std::uint64_t header_points_ = 0;
  std::size_t direction_only_ = 0;
  std::size_t invalid_ = 0;
  bool multi_ = false;
};

}  // namespace

ScanData readE57(const std::filesystem::path& path, const ReadParams& /*params*/) {
  const Stopwatch stopwatch;
  PagedFile file(path);
  E57Decoder decoder(path, file);
  ScanData result = decoder.read();
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
