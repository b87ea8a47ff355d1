#include "engine/io/E57Reader.h"

#include "engine/io/E57Format.h"
#include "engine/io/E57Writer.h"
#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <numbers>
#include <random>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;

/// Two stations with poses; every 10th point invalid (2), every 7th other one direction only (1).
std::vector<E57Scan> twoStations() {
  std::mt19937_64 rng(57);
  std::uniform_real_distribution<double> coord(-5.0, 5.0);
  std::vector<E57Scan> scans(2);
  scans[0].rotation = Eigen::AngleAxisd(std::numbers::pi / 6, Eigen::Vector3d::UnitZ());
  scans[0].translation_m = {100.0, -50.0, 2.0};
  scans[1].rotation = Eigen::AngleAxisd(0.35, Eigen::Vector3d(1, 1, 1).normalized());
  scans[1].translation_m = {-3.0, 4.0, 0.5};
  for (E57Scan& scan : scans) {
    for (std::size_t i = 0; i < 1000; ++i) {
      scan.points_m.emplace_back(coord(rng), coord(rng), coord(rng));
      scan.invalid_state.push_back(i % 10 == 0 ? 2 : (i % 7 == 0 ? 1 : 0));
    }
  }
  return scans;
}

/// The valid points of `scans` in the file frame, millimetres, in file order.
std::vector<Eigen::Vector3d> expectedMm(const std::vector<E57Scan>& scans,
                                        std::vector<std::uint16_t>* station = nullptr) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t s = 0; s < scans.size(); ++s) {
    for (std::size_t i = 0; i < scans[s].points_m.size(); ++i) {
      if (!scans[s].invalid_state.empty() && scans[s].invalid_state[i] != 0) continue;
      out.push_back((scans[s].rotation * scans[s].points_m[i] + scans[s].translation_m) * 1000.0);
      if (station != nullptr) station->push_back(static_cast<std::uint16_t>(s));
    }
  }
  return out;
}

struct Encoding {
  const char* name;
  E57Coordinates coordinates;
  double tolerance_mm;
};

class E57RoundTrip : public ::testing::TestWithParam<Encoding> {};

TEST_P(E57RoundTrip, TwoPosedStationsReadBack) {
  const Encoding& encoding = GetParam();
  testing::TempDir dir;
  const std::vector<E57Scan> scans = twoStations();
  // 7 records a packet: 17-bit coordinates and 10-bit intensities straddle packets.
  writeE57(dir / "two.e57", scans, {.coordinates = encoding.coordinates, .packet_records = 7});
  const ScanData data = readScan(dir / "two.e57");
  EXPECT_EQ(data.format, ScanFormat::E57);
  EXPECT_EQ(data.stations, 2U);
  EXPECT_EQ(data.header_points, 2000U);
  std::vector<std::uint16_t> station;
  const std::vector<Eigen::Vector3d> expected = expectedMm(scans, &station);
  ASSERT_EQ(data.cloud.size(), expected.size());
  EXPECT_EQ(data.cloud.station, station);
  double worst = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    worst = std::max(worst, (data.cloud.world(i) - expected[i]).norm());
  }
  EXPECT_LT(worst, encoding.tolerance_mm);
  // 100 invalid and 128 direction-only points a station.
  ASSERT_EQ(data.warnings.size(), 1U);
  EXPECT_THAT(data.warnings[0], HasSubstr("skipped 456 of 2000"));
  EXPECT_THAT(data.warnings[0], HasSubstr("256 direction only, 200 invalid"));
}

TEST(E57Reader, EachPoseTranslationIsItsStationOrigin) {
  testing::TempDir dir;
  std::vector<E57Scan> scans = twoStations();
  scans.emplace_back();  // identity pose: the scanner at the file frame's origin
  scans.back().points_m = {{1.0, 2.0, 3.0}};
  writeE57(dir / "three.e57", scans);
  // E57 is metres whatever the caller says.
  const ScanData data = readE57(dir / "three.e57", {.units = Units::Millimetres});
  ASSERT_EQ(data.station_origins_mm.size(), 3U);
  EXPECT_LT((data.station_origins_mm[0] - Eigen::Vector3d(100000.0, -50000.0, 2000.0)).norm(),
            1e-9);
  EXPECT_LT((data.station_origins_mm[1] - Eigen::Vector3d(-3000.0, 4000.0, 500.0)).norm(), 1e-9);
  EXPECT_EQ(data.station_origins_mm[2], Eigen::Vector3d::Zero());
}

INSTANTIATE_TEST_SUITE_P(
    Encodings, E57RoundTrip,
    ::testing::Values(Encoding{"ScaledInteger", E57Coordinates::ScaledInteger, 0.1},
                      Encoding{"FloatSingle", E57Coordinates::FloatSingle, 0.02},
                      Encoding{"FloatDouble", E57Coordinates::FloatDouble, 0.02},
                      Encoding{"Spherical", E57Coordinates::Spherical, 0.02}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(E57Reader, PacketSizeDoesNotChangeThePoints) {
  testing::TempDir dir;
  const std::vector<E57Scan> scans = twoStations();
  writeE57(dir / "small.e57", scans, {.packet_records = 3});
  writeE57(dir / "large.e57", scans, {.packet_records = 4096, .intensity = false});
  const ScanData small = readE57(dir / "small.e57");
  const ScanData large = readE57(dir / "large.e57");
  EXPECT_EQ(small.cloud.origin_mm, large.cloud.origin_mm);
  EXPECT_EQ(small.cloud.points, large.cloud.points);
}

TEST(E57Reader, SingleStationHasNoStationIndexAndIgnoresUnits) {
  testing::TempDir dir;
  E57Scan scan;
  scan.points_m = {{1.0, 2.0, 3.0}, {-0.5, 0.25, 100.0}};
  writeE57(dir / "one.e57", {scan}, {.coordinates = E57Coordinates::FloatDouble});
  for (const Units units : {Units::Millimetres, Units::Metres}) {
    const ScanData data = readE57(dir / "one.e57", {.units = units});
    EXPECT_EQ(data.stations, 1U);
    EXPECT_TRUE(data.cloud.station.empty());
    EXPECT_TRUE(data.warnings.empty());
    ASSERT_EQ(data.cloud.size(), 2U);
    EXPECT_LT((data.cloud.world(1) - Eigen::Vector3d(-500.0, 250.0, 1e5)).norm(), 0.01);
  }
}

TEST(E57Reader, RealPumpScan) {
  const ScanData data = readScan(testing::realDataDir() / "pumpAVisualReferenceImage.e57");
  EXPECT_EQ(data.format, ScanFormat::E57);
  EXPECT_EQ(data.cloud.size(), 155201U);
  EXPECT_EQ(data.header_points, 155201U);
  EXPECT_EQ(data.stations, 1U);
  EXPECT_TRUE(data.warnings.empty());
  // The first record, decoded by hand: 24-bit fields, (raw - 2^23) * 1e-6 m.
  EXPECT_LT((data.cloud.world(0) - Eigen::Vector3d(1702.286, -3193.588, -1841.843)).norm(), 0.001);
  // The file's own cartesianBounds (its pose is the identity).
  const Bounds bounds = boundsOf(data.cloud);
  const Eigen::Vector3d lo(-2903.764, -5301.103, -1899.705);
  const Eigen::Vector3d hi(1721.604, -792.647, 1843.003);
  EXPECT_LT((bounds.min_mm - lo).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((bounds.max_mm - hi).cwiseAbs().maxCoeff(), 0.01);
  // No <pose>: the identity, so the scanner stood at the file's origin.
  ASSERT_EQ(data.station_origins_mm.size(), 1U);
  EXPECT_EQ(data.station_origins_mm[0], Eigen::Vector3d::Zero());
}

// ---- bad files ----

/// The logical bytes of an E57 file (page checksums removed).
std::string logicalBytes(const std::string& file) {
  std::string logical;
  for (std::size_t page = 0; page < file.size() / 1024; ++page) {
    logical.append(file, page * 1024, 1020);
  }
  return logical;
}

/// Pages `logical` again with fresh checksums.
std::string paged(std::string logical) {
  logical.resize((logical.size() + 1019) / 1020 * 1020, '\0');
  testing::poke<std::uint64_t>(logical, 16, logical.size() / 1020 * 1024);
  std::string file;
  for (std::size_t page = 0; page < logical.size() / 1020; ++page) {
    file.append(logical, page * 1020, 1020);
    const std::uint32_t crc = e57_detail::crc32c(
        reinterpret_cast<const unsigned char*>(logical.data() + page * 1020), 1020);
    testing::put(file, crc, /*big=*/true);
  }
  return file;
}

/// A small valid file (`stations` scans of 3 points) whose XML `edit` rewrites (the file is
/// re-paged around it).
std::string withXml(const testing::TempDir& dir,
                    const std::function<std::string(std::string)>& edit, std::size_t stations = 1) {
  E57Scan scan;
  scan.points_m = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  writeE57(dir / "base.e57", std::vector<E57Scan>(stations, scan));
  std::string logical = logicalBytes(testing::readFile(dir / "base.e57"));
  std::uint64_t xml_physical = 0;
  std::uint64_t xml_length = 0;
  std::memcpy(&xml_physical, logical.data() + 24, 8);
  std::memcpy(&xml_length, logical.data() + 32, 8);
  const std::size_t xml_at = static_cast<std::size_t>(e57_detail::physicalToLogical(xml_physical));
  const std::string xml = edit(logical.substr(xml_at, static_cast<std::size_t>(xml_length)));
  logical.resize(xml_at);
  logical += xml;
  testing::poke<std::uint64_t>(logical, 32, xml.size());
  return paged(logical);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

Error readError(const testing::TempDir& dir, const std::string& bytes) {
  testing::writeFile(dir / "bad.e57", bytes);
  return errorFrom([&] { (void)readE57(dir / "bad.e57"); });
}

TEST(E57Reader, XmlWithEntitiesCommentsAndCdataIsRead) {
  testing::TempDir dir;
  const std::string file = withXml(dir, [](std::string xml) {
    return replaced(xml, "<name type=\"String\"><![CDATA[station 1]]></name>",
                    "<name type='String'>a &lt;&amp;&gt; &quot;&apos; &#x41;&#66;</name>"
                    "<!-- a comment -->");
  });
  testing::writeFile(dir / "ok.e57", file);
  const ScanData data = readE57(dir / "ok.e57");
  ASSERT_EQ(data.cloud.size(), 3U);
  EXPECT_LT((data.cloud.world(2) - Eigen::Vector3d(7000, 8000, 9000)).norm(), 0.1);
}

TEST(E57Reader, IndexAndIgnoredPacketsAreSkipped) {
  testing::TempDir dir;
  const std::string good = withXml(dir, [](std::string xml) { return xml; });
  std::string logical = logicalBytes(good);
  // The one section starts right after the 48-byte header; its packets after 32 more.
  const std::size_t section = 48;
  std::string inserted;
  for (const char type : {'\0', '\2'}) {
    inserted += type;
    inserted += '\0';
    testing::put<std::uint16_t>(inserted, 7);  // 8 bytes
    inserted.append(4, '\x55');
  }
  logical.insert(section + 32, inserted);
  std::uint64_t length = 0;
  std::memcpy(&length, logical.data() + section + 8, 8);
  testing::poke<std::uint64_t>(logical, section + 8, length + inserted.size());
  std::uint64_t xml_physical = 0;
  std::memcpy(&xml_physical, logical.data() + 24, 8);
  testing::poke<std::uint64_t>(
      logical, 24,
      e57_detail::logicalToPhysical(e57_detail::physicalToLogical(xml_physical) + inserted.size()));
  testing::writeFile(dir / "skips.e57", paged(logical));
  const ScanData data = readE57(dir / "skips.e57");
  ASSERT_EQ(data.cloud.size(), 3U);
  EXPECT_LT((data.cloud.world(1) - Eigen::Vector3d(4000, 5000, 6000)).norm(), 0.1);

  logical[section + 32] = '\3';
  testing::writeFile(dir / "unknown.e57", paged(logical));
  EXPECT_THAT(errorFrom([&] { (void)readE57(dir / "unknown.e57"); }).what(),
              HasSubstr("has the unknown type 3"));
}

TEST(E57Reader, BadCrcIsRefused) {
  testing::TempDir dir;
  E57Scan scan;
  for (int i = 0; i < 500; ++i) scan.points_m.emplace_back(i * 0.01, 1.0, 2.0);
  writeE57(dir / "good.e57", {scan});
  std::string bytes = testing::readFile(dir / "good.e57");
  ASSERT_GT(bytes.size(), 2048U);
  bytes[1024 + 100] = static_cast<char>(bytes[1024 + 100] ^ 0x10);
  const Error e = readError(dir, bytes);
  EXPECT_EQ(e.stage(), "io.e57");
  EXPECT_THAT(e.what(), HasSubstr("page 1 (bytes 1024-2047) fails its CRC-32C check"));
  EXPECT_THAT(e.what(), HasSubstr("bad.e57 (E57)"));
}

TEST(E57Reader, TruncatedFileIsRefused) {
  testing::TempDir dir;
  const std::string good = withXml(dir, [](std::string xml) { return xml; });
  EXPECT_THAT(readError(dir, good.substr(0, good.size() - 1024)).what(),
              HasSubstr("truncated or padded file: the header says"));
  EXPECT_THAT(readError(dir, good.substr(0, 30)).what(), HasSubstr("truncated file"));
}

TEST(E57Reader, WrongSignatureIsRefused) {
  testing::TempDir dir;
  std::string bytes = withXml(dir, [](std::string xml) { return xml; });
  bytes[7] = '8';
  EXPECT_THAT(readError(dir, bytes).what(), HasSubstr("not an E57 file"));
}

TEST(E57Reader, BadXmlIsRefused) {
  testing::TempDir dir;
  const auto bad = [&](const std::string& from, const std::string& to) {
    return std::string(
        readError(dir, withXml(dir, [&](std::string xml) { return replaced(xml, from, to); }))
            .what());
  };
  EXPECT_THAT(bad("</data3D>", "</data3X>"),
              HasSubstr("bad XML section: </data3X> closes <data3D>"));
  EXPECT_THAT(bad("</e57Root>", ""), HasSubstr("<e57Root> is not closed"));
  EXPECT_THAT(bad("<name type=\"String\">", "<name type=String>"),
              HasSubstr("attribute type of <name> is not quoted"));
  EXPECT_THAT(bad("station 1]]>", "station 1]]>&bogus;"), HasSubstr("unknown entity &bogus;"));
  EXPECT_THAT(bad("recordCount=\"3\"", "recordCount=\"x\""),
              HasSubstr("<points> attribute recordCount is \"x\", not an integer"));
}

TEST(E57Reader, InconsistentContentIsRefused) {
  testing::TempDir dir;
  const auto bad = [&](const std::string& from, const std::string& to) {
    return readError(dir, withXml(dir, [&](std::string xml) { return replaced(xml, from, to); }));
  };
  // More records than the section could hold: refused before allocating.
  EXPECT_THAT(bad("recordCount=\"3\"", "recordCount=\"3000000000000\"").what(),
              HasSubstr("could hold"));
  // Also when it is the second scan's count, which comes after the first's points.
  const std::string second = withXml(
      dir,
      [](std::string xml) {
        const std::size_t at = xml.rfind("recordCount=\"3\"");
        return xml.replace(at, 15, "recordCount=\"3000000000000\"");
      },
      2);
  EXPECT_THAT(readError(dir, second).what(), HasSubstr("scan 1: recordCount 3000000000000"));
  // The data ends before the records do.
  EXPECT_THAT(bad("recordCount=\"3\"", "recordCount=\"9\"").what(), HasSubstr("truncated data"));
  EXPECT_THAT(bad("cartesianZ", "cartesianW").what(), HasSubstr("has neither cartesianX/Y/Z"));
  const std::string no_data3d = withXml(dir, [](std::string xml) {
    return replaced(replaced(xml, "<data3D ", "<data3Q "), "</data3D>", "</data3Q>");
  });
  EXPECT_THAT(readError(dir, no_data3d).what(), HasSubstr("no data3D scan"));
  const Error string_field =
      bad("<prototype type=\"Structure\">", "<prototype type=\"Structure\"><n type=\"String\"/>");
  EXPECT_EQ(string_field.kind(), ErrorKind::Unsupported);
  EXPECT_THAT(string_field.what(), HasSubstr("<n> of type \"String\" is not supported"));
}

TEST(E57Reader, AllPointsInvalidIsRefused) {
  testing::TempDir dir;
  E57Scan scan;
  scan.points_m = {{1, 2, 3}, {4, 5, 6}};
  scan.invalid_state = {2, 1};
  writeE57(dir / "invalid.e57", {scan});
  EXPECT_THAT(errorFrom([&] { (void)readE57(dir / "invalid.e57"); }).what(),
              HasSubstr("all 2 points are marked invalid"));
}

TEST(E57Reader, CorruptContentWithValidChecksumsNeverCrashes) {
  testing::TempDir dir;
  writeE57(dir / "base.e57", twoStations(), {.packet_records = 50});
  const std::string logical = logicalBytes(testing::readFile(dir / "base.e57"));
  std::mt19937_64 rng(8);
  std::uniform_int_distribution<std::size_t> where(48, logical.size() - 1);
  std::uniform_int_distribution<int> value(0, 255);
  int refused = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::string bad = logical;
    for (int k = 0; k < 4; ++k) bad[where(rng)] = static_cast<char>(value(rng));
    testing::writeFile(dir / "bad.e57", paged(bad));
    try {
      const ScanData data = readE57(dir / "bad.e57");
      EXPECT_LE(data.cloud.size(), 2000U);
    } catch (const Error& e) {
      EXPECT_EQ(e.stage(), "io.e57");
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
}

TEST(E57Writer, RefusesBadInput) {
  testing::TempDir dir;
  E57Scan scan;
  scan.points_m = {{1, 2, 3}};
  scan.invalid_state = {0, 0};
  EXPECT_THAT(errorFrom([&] { writeE57(dir / "x.e57", {scan}); }).what(),
              HasSubstr("1 points but 2 invalid states"));
  EXPECT_THAT(errorFrom([&] { writeE57(dir / "x.e57", {}); }).what(),
              HasSubstr("no scans to write"));
  scan.invalid_state.clear();
  scan.points_m[0].y() = std::nan("");
  EXPECT_THAT(errorFrom([&] { writeE57(dir / "x.e57", {scan}); }).what(),
              HasSubstr("scan 0 has a NaN or Inf point"));
}

}  // namespace
}  // namespace towerscan::engine
