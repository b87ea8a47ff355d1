#include "storage/Store.h"

#include "tests/support/PostgresSupport.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <vector>

namespace towerscan::storage {
namespace {

Id addScan(Store& store, const testing::TempDir& dir) {
  const NewScan scan{"T1", "S13", 13, "mm", "ply", std::nullopt, 10, "00", std::nullopt};
  return testing::addScan(store, SharedDirStore(dir.path()), scan).scan_id;
}

using FaceSamplesTest = ::testing::TestWithParam<Backend>;

TEST_P(FaceSamplesTest, RoundTripReplaceAndMissingSide) {
  testing::TempDir dir;
  const testing::TestDatabase database(GetParam(), dir / "towerscan.db");
  const auto opened = database.openStore();
  Store& store = *opened;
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

TEST_P(FaceSamplesTest, SurviveReopening) {
  testing::TempDir dir;
  const testing::TestDatabase database(GetParam(), dir / "towerscan.db");
  const std::vector<float> xy = {10.0f, 20.0f, 30.0f, 40.0f};
  Id scan = 0;
  {
    const auto store = database.openStore();
    scan = addScan(*store, dir);
    store->putFaceSamples(scan, xy, xy);
  }
  EXPECT_EQ(database.openStore()->faceSample(scan, "lower"), xy);
}

INSTANTIATE_TEST_SUITE_P(Backends, FaceSamplesTest, testing::bothBackends(), testing::backendName);

}  // namespace
}  // namespace towerscan::storage
