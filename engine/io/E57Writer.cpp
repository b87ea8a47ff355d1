// ASTM E2807-11 (E57) writer: the subset E57Reader reads, so tests and tools can make
// multi-station files. Layout: the 48-byte file header, one compressedVector section per scan
// (section header, then data packets of bit-packed bytestreams, one per prototype field; a
// field's values continue from one packet to the next), then the XML; the logical bytes are
// cut into 1024-byte pages, each closed by its big-endian CRC-32C.
#include "engine/io/E57Writer.h"

#include "engine/core/Error.h"
#include "engine/io/E57Format.h"
#include "engine/io/OutputFile.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <utility>

namespace towerscan::engine {
namespace {

using namespace e57_detail;

template <typename T>
void put(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out.append(raw, sizeof(T));
}

template <typename T>
void poke(std::string& out, std::size_t offset, T value) {
  std::memcpy(out.data() + offset, &value, sizeof(T));
}

std::string number(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

/// Packs values least significant bit first, as E57 bytestreams are.
class BitWriter {
 public:
  void put(std::uint64_t value, unsigned bits) {
    while (bits > 0) {
      const unsigned take = std::min(bits, 8U - used_);
      partial_ |= static_cast<unsigned>(value & ((1U << take) - 1)) << used_;
      used_ += take;
      value >>= take;
      bits -= take;
      if (used_ == 8) {
        bytes_ += static_cast<char>(partial_);
        partial_ = 0;
        used_ = 0;
      }
    }
  }
  /// The whole bytes so far; the bits of an unfinished byte stay for the next packet
  /// unless `last`, which pads them out.
  std::string drain(bool last) {
    if (last && used_ > 0) {
      bytes_ += static_cast<char>(partial_);
      partial_ = 0;
      used_ = 0;
    }
    return std::exchange(bytes_, {});
  }

 private:
  std::string bytes_;
  unsigned partial_ = 0;
  unsigned used_ = 0;
};

/// A prototype field: its XML and how record i is encoded.
struct Field {
  std::string xml;
  unsigned bits = 0;
  std::function<std::uint64_t(std::size_t)> encode;
};

void padTo4(std::string& logical) {
  while (logical.size() % 4 != 0) logical += '\0';
}

std::vector<Field> fieldsOf(const E57Scan& scan, const E57WriteParams& params) {
  std::vector<Field> fields;
  const auto& p = scan.points_m;
  static constexpr const char* kAxes[] = {"cartesianX", "cartesianY", "cartesianZ"};
  switch (params.coordinates) {
    case E57Coordinates::ScaledInteger:
      for (int a = 0; a < 3; ++a) {
        std::int64_t lo = 0;
        std::int64_t hi = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          const std::int64_t raw = std::llround(p[i][a] / params.scale_m);
          lo = i == 0 ? raw : std::min(lo, raw);
          hi = i == 0 ? raw : std::max(hi, raw);
        }
        const double scale = params.scale_m;
        fields.push_back({std::string("<") + kAxes[a] + " type=\"ScaledInteger\" minimum=\"" +
                              std::to_string(lo) + "\" maximum=\"" + std::to_string(hi) +
                              "\" scale=\"" + number(scale) + "\"/>",
                          integerBits(lo, hi), [&p, a, lo, scale](std::size_t i) {
                            return static_cast<std::uint64_t>(std::llround(p[i][a] / scale) - lo);
                          }});
      }
      break;
    case E57Coordinates::FloatDouble:
    case E57Coordinates::FloatSingle: {
      const bool single = params.coordinates == E57Coordinates::FloatSingle;
      for (int a = 0; a < 3; ++a) {
        fields.push_back({std::string("<") + kAxes[a] + " type=\"Float\" precision=\"" +
                              (single ? "single" : "double") + "\"/>",
                          single ? 32U : 64U, [&p, a, single](std::size_t i) -> std::uint64_t {
                            if (single)
                              return std::bit_cast<std::uint32_t>(static_cast<float>(p[i][a]));
                            return std::bit_cast<std::uint64_t>(p[i][a]);
                          }});
      }
      break;
    }
    case E57Coordinates::Spherical: {
      const auto range = [&p](std::size_t i) { return std::bit_cast<std::uint64_t>(p[i].norm()); };
      const auto azimuth = [&p](std::size_t i) {
        return std::bit_cast<std::uint64_t>(std::atan2(p[i].y(), p[i].x()));
      };
      const auto elevation = [&p](std::size_t i) {
        const double r = p[i].norm();
        return std::bit_cast<std::uint64_t>(r > 0 ? std::asin(p[i].z() / r) : 0.0);
      };
      fields.push_back({"<sphericalRange type=\"Float\"/>", 64, range});
      fields.push_back({"<sphericalAzimuth type=\"Float\"/>", 64, azimuth});
      fields.push_back({"<sphericalElevation type=\"Float\"/>", 64, elevation});
      break;
    }
  }
  if (params.intensity) {
    fields.push_back({"<intensity type=\"Integer\" minimum=\"0\" maximum=\"1023\"/>", 10,
                      [](std::size_t i) { return static_cast<std::uint64_t>(i % 1024); }});
  }
  if (!scan.invalid_state.empty()) {
    const char* name = params.coordinates == E57Coordinates::Spherical ? "sphericalInvalidState"
                                                                       : "cartesianInvalidState";
    fields.push_back({std::string("<") + name + " type=\"Integer\" minimum=\"0\" maximum=\"2\"/>",
                      2, [&scan](std::size_t i) { return std::uint64_t{scan.invalid_state[i]}; }});
  }
  return fields;
}

/// Appends the scan's section to `logical`; returns its physical offset.
std::uint64_t writeSection(std::string& logical, const std::vector<Field>& fields,
                           std::size_t records, std::size_t packet_records) {
  padTo4(logical);
  const std::size_t section = logical.size();
  logical += '\1';
  logical.append(7, '\0');
  put<std::uint64_t>(logical, 0);  // section length, set below
  put<std::uint64_t>(logical, logicalToPhysical(section + kSectionHeaderBytes));
  put<std::uint64_t>(logical, 0);  // no index packet

  std::size_t bits_per_record = 0;
  for (const Field& f : fields) bits_per_record += f.bits;
  const std::size_t header = kDataPacketHeaderBytes + 2 * fields.size();
  // Room for the record bits plus one partial byte per stream and the padding to 4.
  const std::size_t fit = (kMaxPacketBytes - header - fields.size() - 4) * 8 / bits_per_record;
  const std::size_t per_packet = std::min(packet_records, fit);
  std::vector<BitWriter> streams(fields.size());
  for (std::size_t first = 0; first < records; first += per_packet) {
    const std::size_t last = std::min(records, first + per_packet);
    std::vector<std::string> buffers;
    for (std::size_t f = 0; f < fields.size(); ++f) {
      for (std::size_t i = first; i < last; ++i)
        streams[f].put(fields[f].encode(i), fields[f].bits);
      buffers.push_back(streams[f].drain(last == records));
    }
    std::string packet;
    packet += '\1';
    packet += '\0';
    put<std::uint16_t>(packet, 0);  // length - 1, set below
    put<std::uint16_t>(packet, static_cast<std::uint16_t>(fields.size()));
    for (const std::string& b : buffers)
      put<std::uint16_t>(packet, static_cast<std::uint16_t>(b.size()));
    for (const std::string& b : buffers) packet += b;
    padTo4(packet);
    poke<std::uint16_t>(packet, 2, static_cast<std::uint16_t>(packet.size() - 1));
    logical += packet;
  }
  poke<std::uint64_t>(logical, section + 8, logical.size() - section);
  return logicalToPhysical(section);
}

std::string scanXml(const E57Scan& scan, std::size_t s, const std::vector<Field>& fields,
                    std::uint64_t section) {
  const Eigen::Quaterniond& q = scan.rotation;
  const Eigen::Vector3d& t = scan.translation_m;
  const auto flt = [](const char* name, double v) {
    return std::string("<") + name + " type=\"Float\">" + number(v) + "</" + name + ">";
  };
  std::string xml =
      "<vectorChild type=\"Structure\">\n<guid type=\"String\"><![CDATA[{towerscan-scan-" +
      std::to_string(s) + "}]]></guid>\n<name type=\"String\"><![CDATA[station " +
      std::to_string(s + 1) + "]]></name>\n";
  xml += "<pose type=\"Structure\"><rotation type=\"Structure\">" + flt("w", q.w()) +
         flt("x", q.x()) + flt("y", q.y()) + flt("z", q.z()) +
         "</rotation><translation type=\"Structure\">" + flt("x", t.x()) + flt("y", t.y()) +
         flt("z", t.z()) + "</translation></pose>\n";
  xml += "<points type=\"CompressedVector\" fileOffset=\"" + std::to_string(section) +
         "\" recordCount=\"" + std::to_string(scan.points_m.size()) +
         "\">\n<prototype type=\"Structure\">\n";
  for (const Field& f : fields) xml += f.xml + "\n";
  xml +=
      "</prototype>\n<codecs type=\"Vector\" allowHeterogeneousChildren=\"1\"/>\n</points>\n"
      "</vectorChild>\n";
  return xml;
}

}  // namespace

void writeE57(const std::filesystem::path& path, const std::vector<E57Scan>& scans,
              const E57WriteParams& params) {
  const auto fail = [&path](const std::string& why) {
    return Error("io.e57", path.string() + ": " + why);
  };
  if (scans.empty()) throw fail("no scans to write");
  if (params.packet_records == 0) throw fail("packet_records must be at least 1");
  if (!(params.scale_m > 0.0)) throw fail("scale_m must be positive");

  std::string logical(kFileHeaderBytes, '\0');
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<e57Root type=\"Structure\" "
      "xmlns=\"http://www.astm.org/COMMIT/E57/2010-e57-v1.0\">\n<formatName "
      "type=\"String\"><![CDATA[ASTM E57 3D Imaging Data File]]></formatName>\n<guid "
      "type=\"String\"><![CDATA[{towerscan-file}]]></guid>\n<versionMajor "
      "type=\"Integer\">1</versionMajor>\n<versionMinor type=\"Integer\">0</versionMinor>\n"
      "<coordinateMetadata type=\"String\"/>\n<data3D type=\"Vector\" "
      "allowHeterogeneousChildren=\"1\">\n";
  for (std::size_t s = 0; s < scans.size(); ++s) {
    const E57Scan& scan = scans[s];
    if (!scan.invalid_state.empty() && scan.invalid_state.size() != scan.points_m.size()) {
      throw fail("scan " + std::to_string(s) + " has " + std::to_string(scan.points_m.size()) +
                 " points but " + std::to_string(scan.invalid_state.size()) + " invalid states");
    }
    for (const Eigen::Vector3d& p : scan.points_m) {
      if (!p.allFinite()) throw fail("scan " + std::to_string(s) + " has a NaN or Inf point");
    }
    const std::vector<Field> fields = fieldsOf(scan, params);
    const std::uint64_t section =
        writeSection(logical, fields, scan.points_m.size(), params.packet_records);
    xml += scanXml(scan, s, fields, section);
  }
  xml += "</data3D>\n<images2D type=\"Vector\" allowHeterogeneousChildren=\"1\"/>\n</e57Root>\n";
  padTo4(logical);
  const std::uint64_t xml_physical = logicalToPhysical(logical.size());
  logical += xml;

  const std::uint64_t pages = (logical.size() + kPageDataBytes - 1) / kPageDataBytes;
  logical.resize(pages * kPageDataBytes, '\0');
  std::memcpy(logical.data(), "ASTM-E57", 8);
  poke<std::uint32_t>(logical, 8, 1);
  poke<std::uint32_t>(logical, 12, 0);
  poke<std::uint64_t>(logical, 16, pages * kPageBytes);
  poke<std::uint64_t>(logical, 24, xml_physical);
  poke<std::uint64_t>(logical, 32, xml.size());
  poke<std::uint64_t>(logical, 40, kPageBytes);

  io_detail::OutputFile out(path, "io.e57");
  for (std::uint64_t page = 0; page < pages; ++page) {
    const std::string_view data(logical.data() + page * kPageDataBytes, kPageDataBytes);
    const std::uint32_t crc =
        crc32c(reinterpret_cast<const unsigned char*>(data.data()), data.size());
    std::string checksum;
    put<std::uint32_t>(checksum, __builtin_bswap32(crc));  // big-endian on the page
    out.write(data);
    out.write(checksum);
  }
  out.close();
}

}  // namespace towerscan::engine
