#include "storage/Store.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace towerscan::storage {
namespace {

TEST(StationFiles, AMultiStationScanRecordsEveryStationInItsTransaction) {
  const testing::TempDir dir;
  Store store(dir / "towerscan.db");
  NewScan scan{"T1", "S13", 13, "m", "ptx", "a.ptx", 10, "aa", std::nullopt};
  scan.register_method = "icp";
  const auto [scan_id, job_id] = store.createScan(
      scan, [&](Id id) { return (dir / (std::to_string(id) + ".ptx")).string(); },
      [](Id, Id) {
        return std::pair{202, std::string("{}")};
      },
      [&](Id id) {
        std::vector<StationFileRow> rows(2);
        rows[0] = {
            1,           (dir / (std::to_string(id) + ".ptx")).string(), "ptx", "a.ptx", 10, "aa",
            std::nullopt};
        rows[1] = {
            2,    (dir / (std::to_string(id) + ".s2.ply")).string(),        "ply", "b.ply", 20,
            "bb", Transform{1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
        return rows;
      });
  EXPECT_EQ(store.scan(scan_id)->register_method, "icp");
  const auto rows = store.stationFiles(scan_id);
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[1].index, 2);
  EXPECT_EQ(rows[1].format, "ply");
  EXPECT_EQ(rows[1].original_name, "b.ply");
  EXPECT_EQ(rows[1].size_bytes, 20);
  EXPECT_EQ(rows[1].transform, (Transform{1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}));
  EXPECT_FALSE(rows[0].transform.has_value());
  // Restart's orphan sweep keeps every station file.
  const auto known = store.scanIds();
  EXPECT_NE(std::find(known.begin(), known.end(), scan_id), known.end());
  EXPECT_TRUE(store.job(job_id).has_value());
}

TEST(StationFiles, ASingleFileScanHasNone) {
  const testing::TempDir dir;
  Store store(dir / "towerscan.db");
  const NewScan scan{"T1", "S13", 13, "mm", "ply", std::nullopt, 10, "aa", std::nullopt};
  const auto ids = store.createScan(
      scan, [&](Id id) { return (dir / (std::to_string(id) + ".ply")).string(); },
      [](Id, Id) {
        return std::pair{202, std::string("{}")};
      });
  EXPECT_TRUE(store.stationFiles(ids.first).empty());
  EXPECT_EQ(store.scan(ids.first)->register_method, "none");
}

}  // namespace
}  // namespace towerscan::storage
