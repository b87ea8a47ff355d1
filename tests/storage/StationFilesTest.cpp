#include "storage/Store.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::storage {
namespace {

using StationFiles = ::testing::TestWithParam<Backend>;

TEST_P(StationFiles, AMultiStationScanRecordsEveryStationInItsTransaction) {
  const testing::TempDir dir;
  const SharedDirStore data(dir.path());
  const testing::TestDatabase database(GetParam(), DataDir(dir.path()).databasePath());
  const auto opened = database.openStore();
  Store& store = *opened;
  NewScan scan{"T1", "S13", 13, "m", "ptx", "a.ptx", 10, "aa", std::nullopt};
  scan.register_method = "icp";
  UploadFile first(data);
  first.finish();
  UploadFile second(data);
  second.write("ply", 3);
  second.finish();
  ReceivedFiles files{&first, std::vector<StationFileRow>(2), {&second}};
  files.stations[0] = {1, "", "ptx", "a.ptx", 10, "aa", std::nullopt};
  files.stations[1] = {
      2, "", "ply", "b.ply", 20, "bb", Transform{1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
  const ScanCreation created = store.createScan(scan, files);
  ASSERT_EQ(created.outcome, ScanCreation::Outcome::Created);
  const Id scan_id = created.scan_id;
  EXPECT_EQ(store.scan(scan_id)->register_method, "icp");
  const auto rows = store.stationFiles(scan_id);
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[0].path, "scans/" + std::to_string(scan_id) + ".ptx");
  EXPECT_EQ(rows[1].path, "scans/" + std::to_string(scan_id) + ".s2.ply");
  EXPECT_EQ(testing::readFile(data.resolve(rows[1].path)), "ply");
  EXPECT_EQ(rows[1].index, 2);
  EXPECT_EQ(rows[1].format, "ply");
  EXPECT_EQ(rows[1].original_name, "b.ply");
  EXPECT_EQ(rows[1].size_bytes, 20);
  EXPECT_EQ(rows[1].transform, (Transform{1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}));
  EXPECT_FALSE(rows[0].transform.has_value());
  // Restart's orphan sweep keeps every station file.
  EXPECT_EQ(store.removeOrphanScanFiles(data), 0);
  EXPECT_EQ(testing::readFile(data.resolve(rows[1].path)), "ply");
  EXPECT_TRUE(store.job(created.job_id).has_value());
}

TEST_P(StationFiles, ASingleFileScanHasNone) {
  const testing::TempDir dir;
  const SharedDirStore data(dir.path());
  const testing::TestDatabase database(GetParam(), DataDir(dir.path()).databasePath());
  const auto opened = database.openStore();
  Store& store = *opened;
  const NewScan scan{"T1", "S13", 13, "mm", "ply", std::nullopt, 10, "aa", std::nullopt};
  const Id scan_id = testing::addScan(store, data, scan).scan_id;
  EXPECT_TRUE(store.stationFiles(scan_id).empty());
  EXPECT_EQ(store.scan(scan_id)->register_method, "none");
}

INSTANTIATE_TEST_SUITE_P(Backends, StationFiles, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
