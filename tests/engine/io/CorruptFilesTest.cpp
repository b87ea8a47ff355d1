// Truncated and byte-flipped copies of valid files of every format: each read must either
// succeed or throw engine::Error, never crash or throw anything else (seeded).
#include "engine/core/Error.h"
#include "engine/io/PlyWriter.h"
#include "engine/io/PtxWriter.h"
#include "engine/io/ScanReader.h"
#include "engine/io/XyzWriter.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <random>

namespace towerscan::engine {
namespace {

Cloud smallCloud() {
  Cloud cloud;
  cloud.origin_mm = {2.5e6, 1.2e6, 3e4};
  for (int i = 0; i < 40; ++i) {
    cloud.points.emplace_back(static_cast<float>(i) * 10.0F, static_cast<float>(i % 7) * 3.0F,
                              static_cast<float>(i % 3) * 100.0F);
  }
  return cloud;
}

std::vector<std::pair<std::string, std::string>> validFiles(const testing::TempDir& dir) {
  const Cloud cloud = smallCloud();
  writePly(dir / "a.ply", cloud);
  writePly(dir / "b.ply", cloud, {.encoding = PlyEncoding::Ascii});
  writePly(dir / "c.ply", cloud, {.encoding = PlyEncoding::BinaryBigEndian});
  writeXyz(dir / "d.xyz", cloud);
  PtxStation station;
  station.cloud = cloud;
  station.columns = 5;
  station.rows = 8;
  writePtx(dir / "e.ptx", {station, station});
  std::vector<std::pair<std::string, std::string>> files;
  for (const char* name : {"a.ply", "b.ply", "c.ply", "d.xyz", "e.ptx"}) {
    files.emplace_back(name, testing::readFile(dir / name));
  }
  for (const char* name : {"pdal_sample_c.las", "pcl_room_scan1.pcd"}) {
    std::string bytes = testing::readFile(testing::realDataDir() / name);
    bytes.resize(std::min<std::size_t>(bytes.size(), 20000));  // a truncated start is enough
    files.emplace_back(name, bytes);
  }
  files.emplace_back("f.pcd",
                     "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                     "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
                     "1 2 3\n4 5 6\n7 8 9\n");
  return files;
}

TEST(CorruptFiles, ReadOrThrowEngineError) {
  testing::TempDir dir;
  std::mt19937_64 rng(20261212);
  std::size_t read = 0;
  std::size_t refused = 0;
  for (const auto& [name, bytes] : validFiles(dir)) {
    const auto path = dir / ("corrupt-" + name);
    for (int trial = 0; trial < 150; ++trial) {
      std::string mutated = bytes;
      if (trial % 2 == 0) {
        mutated.resize(std::uniform_int_distribution<std::size_t>(0, bytes.size())(rng));
      } else {
        const int flips = 1 + trial % 5;
        for (int f = 0; f < flips; ++f) {
          const std::size_t at =
              std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(rng);
          mutated[at] = static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
        }
      }
      testing::writeFile(path, mutated);
      try {
        const ScanData data = readScan(path);
        EXPECT_FALSE(data.cloud.empty()) << name << " trial " << trial;
        ++read;
      } catch (const Error&) {
        ++refused;
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << " trial " << trial << ": not an engine::Error: " << e.what();
      }
    }
  }
  // Both outcomes occur, so the mutations neither all break nor all miss the parsers.
  EXPECT_GT(read, 50U);
  EXPECT_GT(refused, 300U);
}

}  // namespace
}  // namespace towerscan::engine
