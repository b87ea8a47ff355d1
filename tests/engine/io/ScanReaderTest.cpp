#include "engine/io/ScanReader.h"

#include "engine/io/PlyWriter.h"
#include "tests/engine/io/IoTestSupport.h"
#include "tests/support/TestSupport.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using testing::errorFrom;
using ::testing::HasSubstr;

const std::string kPly =
    "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n1 2 3\n";
const std::string kPcd =
    "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n";
const std::string kPtx =
    "1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 2 3 0.5\n";

TEST(ScanFormat, NamesAndExtensions) {
  EXPECT_EQ(formatName(ScanFormat::Pcd), "pcd");
  EXPECT_EQ(formatName(ScanFormat::E57), "e57");
  EXPECT_EQ(formatFromExtension("a/b/scan.PLY"), ScanFormat::Ply);
  EXPECT_EQ(formatFromExtension("scan.laz"), ScanFormat::Laz);
  EXPECT_EQ(formatFromExtension("scan.txt"), ScanFormat::Xyz);
  EXPECT_EQ(formatFromExtension("scan.ptx"), ScanFormat::Ptx);
  EXPECT_EQ(formatFromExtension("scan"), std::nullopt);
  EXPECT_EQ(formatFromExtension("scan.obj"), std::nullopt);
}

TEST(Units, ParsedFromMmOrM) {
  EXPECT_EQ(parseUnits("mm"), Units::Millimetres);
  EXPECT_EQ(parseUnits("m"), Units::Metres);
  EXPECT_EQ(parseUnits("ft"), std::nullopt);
  EXPECT_EQ(unitScaleMm(Units::Metres), 1000.0);
}

TEST(Units, DefaultsAreMetresForPtxAndE57Only) {
  EXPECT_EQ(defaultUnits(ScanFormat::Ptx), Units::Metres);
  EXPECT_EQ(defaultUnits(ScanFormat::E57), Units::Metres);
  for (const ScanFormat f : {ScanFormat::Ply, ScanFormat::Pcd, ScanFormat::Xyz, ScanFormat::Pts,
                             ScanFormat::Csv, ScanFormat::Las}) {
    EXPECT_EQ(defaultUnits(f), Units::Millimetres) << formatName(f);
  }
  testing::TempDir dir;
  testing::writeFile(dir / "one.ply", kPly);
  const ScanData ply = readScan(dir / "one.ply");
  EXPECT_EQ(ply.units, Units::Millimetres);
  EXPECT_LT((ply.cloud.world(0) - Eigen::Vector3d(1.0, 2.0, 3.0)).norm(), 1e-4);
  const ScanData metres = readScan(dir / "one.ply", {.units = Units::Metres});
  EXPECT_EQ(metres.units, Units::Metres);
  EXPECT_LT((metres.cloud.world(0) - Eigen::Vector3d(1000.0, 2000.0, 3000.0)).norm(), 1e-3);
}

TEST(ScanFormat, SniffedFromContent) {
  testing::TempDir dir;
  const std::vector<std::pair<std::string, ScanFormat>> cases = {
      {kPly, ScanFormat::Ply},
      {kPcd, ScanFormat::Pcd},
      {kPtx, ScanFormat::Ptx},
      {"2\n1 2 3\n4 5 6\n", ScanFormat::Pts},
      {"1,2,3\n4,5,6\n", ScanFormat::Csv},
      {"x y z\n1 2 3\n", ScanFormat::Xyz},
      {"ASTM-E57" + std::string(40, '\0'), ScanFormat::E57},
  };
  for (const auto& [content, format] : cases) {
    testing::writeFile(dir / "scan", content);
    EXPECT_EQ(sniffFormat(dir / "scan"), format) << content;
  }
}

TEST(ReadScan, UsesTheSniffedFormatWithoutExtension) {
  testing::TempDir dir;
  testing::writeFile(dir / "upload", kPtx);
  const ScanData data = readScan(dir / "upload");
  EXPECT_EQ(data.format, ScanFormat::Ptx);
  EXPECT_EQ(data.cloud.size(), 1U);
  EXPECT_GE(data.elapsed_ms, 0.0);
}

TEST(ReadScan, ExtensionAndContentMustAgree) {
  testing::TempDir dir;
  testing::writeFile(dir / "scan.ply", kPcd);
  const Error e = errorFrom([&] { (void)readScan(dir / "scan.ply"); });
  EXPECT_EQ(e.stage(), "io");
  EXPECT_THAT(e.what(), HasSubstr("scan.ply: the extension says PLY but the content is PCD"));
}

TEST(ReadScan, ForcedFormatIsConfirmedToo) {
  testing::TempDir dir;
  testing::writeFile(dir / "upload.bin", kPly);
  EXPECT_EQ(readScan(dir / "upload.bin", {.format = ScanFormat::Ply}).cloud.size(), 1U);
  const Error e =
      errorFrom([&] { (void)readScan(dir / "upload.bin", {.format = ScanFormat::Las}); });
  EXPECT_THAT(e.what(), HasSubstr("the requested format says LAS but the content is PLY"));
}

TEST(ReadScan, TextFormatsAreInterchangeable) {
  testing::TempDir dir;
  testing::writeFile(dir / "scan.xyz", "2\n1 2 3\n4 5 6\n");  // PTS content in a .xyz
  const ScanData data = readScan(dir / "scan.xyz", {.units = Units::Metres});
  EXPECT_EQ(data.format, ScanFormat::Xyz);
  ASSERT_EQ(data.cloud.size(), 2U);
  EXPECT_NEAR(data.cloud.world(1).x(), 4000.0, 1e-6);
}

TEST(ReadScan, E57GoesToItsReaderAndLazIsUnsupported) {
  testing::TempDir dir;
  testing::writeFile(dir / "scan.e57", "ASTM-E57" + std::string(40, '\0'));
  Error e = errorFrom([&] { (void)readScan(dir / "scan.e57"); });
  EXPECT_EQ(e.stage(), "io.e57");
  EXPECT_THAT(e.what(), HasSubstr("E57 version 0 is not supported"));

  std::string laz(227, '\0');
  laz.replace(0, 4, "LASF");
  laz[104] = static_cast<char>(0x83);
  testing::writeFile(dir / "scan.laz", laz);
  e = errorFrom([&] { (void)readScan(dir / "scan.laz"); });
  EXPECT_EQ(e.kind(), ErrorKind::Unsupported);
  EXPECT_THAT(e.what(), HasSubstr("LAZ is compressed; decompress it first"));
}

TEST(ReadScan, UnknownEmptyAndMissingFiles) {
  testing::TempDir dir;
  testing::writeFile(dir / "scan.bin", std::string("\x7f"
                                                   "ELF\0\0\1",
                                                   7));
  Error e = errorFrom([&] { (void)readScan(dir / "scan.bin"); });
  EXPECT_EQ(e.kind(), ErrorKind::InvalidInput);
  EXPECT_THAT(e.what(), HasSubstr("scan.bin: unknown format"));

  testing::writeFile(dir / "empty.ply", "");
  e = errorFrom([&] { (void)readScan(dir / "empty.ply"); });
  EXPECT_THAT(e.what(), HasSubstr("empty"));

  e = errorFrom([&] { (void)readScan(dir / "missing.ply"); });
  EXPECT_EQ(e.kind(), ErrorKind::NotFound);
  EXPECT_THAT(e.what(), HasSubstr("missing.ply"));
}

}  // namespace
}  // namespace towerscan::engine
