#include "storage/Store.h"

#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <vector>

namespace towerscan::storage {
namespace {

Id addScan(Store& store, const testing::TempDir& dir) {
  const NewScan scan{"T1", "S13", 13, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
  return testing::addScan(store, DataDir(dir.path()), scan).scan_id;
}

TEST(FaceSamplesTest, RoundTripReplaceAndMissingSide) {
  testing::TempDir dir;
  Store store(dir / "towerscan.db");
  const Id scan = addScan(store, dir);
  EXPECT_FALSE(store.faceSample(scan, "upper"));

  const std::vector<float> upper = {1.5f, -2.25f, 6300.125f, 4199.5f};
  const std::vector<float> lower = {-7.0f, 8.0f};
  store.putFaceSamples(scan, upper, lower);
  EXPECT_EQ(store.faceSample(scan, "upper"), upper);
  EXPECT_EQ(store.faceSample(scan, "lower"), lower);

  // A new analysis without a lower face leaves no stale lower sample behind.
  const std::vector<float> again = {3.0f, 4.0f};
  store.putFaceSamples(scan, again, {});
  EXPECT_EQ(store.faceSample(scan, "upper"), again);
  EXPECT_FALSE(store.faceSample(scan, "lower"));
}

TEST(FaceSamplesTest, SurviveReopening) {
  testing::TempDir dir;
  const std::vector<float> xy = {10.0f, 20.0f, 30.0f, 40.0f};
  Id scan = 0;
  {
    Store store(dir / "towerscan.db");
    scan = addScan(store, dir);
    store.putFaceSamples(scan, xy, xy);
  }
  Store reopened(dir / "towerscan.db");
  EXPECT_EQ(reopened.faceSample(scan, "lower"), xy);
}

}  // namespace
}  // namespace towerscan::storage
