// The erection of a stored tower (service/Erection.h): the hand-built tower's analyses stored as
// the worker stores them, erected from the store, against the engine's erection of the same
// faces; then a missing, a re-scanned and an unordered segment, and the tower's own tolerances.
#include "service/Erection.h"

#include "engine/core/Error.h"
#include "service/StoredAnalysis.h"
#include "tests/engine/assembly/TowerFixture.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <sstream>

namespace towerscan::service {
namespace {

using engine::fixture::tilted;

std::vector<engine::fixture::TowerSegmentDesign> design() {
  return {tilted(0.1e-3, -0.1e-3, 0.4e-3, 0.1e-3), tilted(-0.1e-3, 0.0, 0.3e-3, 0.2e-3),
          tilted(0.0, -0.2e-3, 0.6e-3, 0.3e-3), tilted(0.1e-3, 0.1e-3, -0.2e-3, 0.7e-3)};
}

std::string text(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(17);
  out << v.x() << "," << v.y() << "," << v.z();
  return out.str();
}

struct StoredTower {
  testing::TempDir dir;
  storage::SharedDirStore data{dir.path()};
  storage::Store store{storage::DataDir(dir.path()).databasePath()};
  engine::fixture::FixtureTower tower = engine::fixture::buildTower(design(), 60.0);

  /// Records a scan of segment `k` (order k + 1) and, when `analysed`, its stored analysis.
  storage::Id addSegmentScan(std::size_t k, bool analysed) {
    const storage::NewScan scan{"T1",
                                "S" + std::to_string(k + 1),
                                static_cast<std::int64_t>(k + 1),
                                "mm",
                                "ply",
                                std::nullopt,
                                3,
                                "ab",
                                std::nullopt,
                                "none",
                                text(*tower.segments[k].design_x)};
    const storage::ScanCreation created = testing::addScan(store, data, scan);
    if (analysed) {
      const auto job = store.claimNextJob();
      EXPECT_TRUE(job.has_value());
      const engine::ScanData read;
      const std::string doc = storedAnalysisText(tower.analyses[k], engine::AnalysisParams{},
                                                 engine::Execution{}, read, nullptr);
      store.completeJob(job->id, created.scan_id, doc, true, true);
    }
    return created.scan_id;
  }
};

TEST(StoredErection, ErectsTheStoredAnalysesAsTheEngineErectsTheFaces) {
  StoredTower t;
  for (std::size_t k = 0; k < 4; ++k) t.addSegmentScan(k, true);
  const TowerErection got = erectStoredTower(t.store, "T1", {});
  engine::ErectionParams params;
  const engine::ErectionResult want = engine::erectTower(t.tower.segments, params);
  ASSERT_EQ(got.segments.size(), 4U);
  ASSERT_EQ(got.erection.joints.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& g = got.erection.joints[i];
    const auto& w = want.joints[i];
    ASSERT_TRUE(g.at.has_value()) << g.broken;
    EXPECT_NEAR((g.at->axis_offset_mm - w.at->axis_offset_mm).norm(), 0.0, 1e-6);
    EXPECT_NEAR(g.at->lean_mrad, w.at->lean_mrad, 1e-9);
    EXPECT_EQ(g.pass, w.pass);
  }
  ASSERT_TRUE(got.erection.top && want.top);
  EXPECT_NEAR((got.erection.top->point.axis_offset_mm - want.top->point.axis_offset_mm).norm(), 0.0,
              1e-6);
  EXPECT_EQ(got.erection.pass, want.pass);
  EXPECT_EQ(got.corrections.corrections.size(),
            engine::correctTower(t.tower.segments, want).corrections.size());
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NE(got.scans[k], 0);
}

TEST(StoredErection, AMissingOrUnanalysedSegmentBreaksTheChainThere) {
  StoredTower t;
  t.addSegmentScan(0, true);
  t.addSegmentScan(1, true);
  t.addSegmentScan(3, true);  // order 4: order 3 is missing
  TowerErection got = erectStoredTower(t.store, "T1", {});
  ASSERT_EQ(got.erection.joints.size(), 2U);
  EXPECT_TRUE(got.erection.joints[0].at.has_value());
  EXPECT_NE(got.erection.joints[1].broken.find("order 3 to 3 are missing"), std::string::npos)
      << got.erection.joints[1].broken;
  EXPECT_FALSE(got.erection.joints[1].at.has_value());
  EXPECT_FALSE(got.erection.top.has_value());
  EXPECT_FALSE(got.erection.pass);

  // Order 3 uploaded but not analysed yet: the chain still breaks, naming its job.
  const storage::Id pending = t.addSegmentScan(2, false);
  got = erectStoredTower(t.store, "T1", {});
  ASSERT_EQ(got.erection.joints.size(), 3U);
  EXPECT_NE(got.erection.joints[1].broken.find("scan " + std::to_string(pending) +
                                               " is not analysed: job"),
            std::string::npos)
      << got.erection.joints[1].broken;
  EXPECT_FALSE(got.erection.top.has_value());

  // Once analysed, the whole chain stands.
  const auto job = t.store.claimNextJob();
  ASSERT_TRUE(job.has_value());
  t.store.completeJob(job->id, pending,
                      storedAnalysisText(t.tower.analyses[2], {}, {}, engine::ScanData{}, nullptr),
                      true, true);
  got = erectStoredTower(t.store, "T1", {});
  EXPECT_TRUE(got.erection.top.has_value());
  for (const auto& j : got.erection.joints) EXPECT_TRUE(j.broken.empty()) << j.broken;
}

TEST(StoredErection, ARescanReplacesTheSegmentsAnalysis) {
  StoredTower t;
  for (std::size_t k = 0; k < 4; ++k) t.addSegmentScan(k, true);
  const storage::Id rescan = t.addSegmentScan(1, false);
  const TowerErection got = erectStoredTower(t.store, "T1", {});
  EXPECT_EQ(got.scans[1], rescan);
  EXPECT_FALSE(got.erection.joints[0].broken.empty());
  EXPECT_FALSE(got.erection.top.has_value());
}

TEST(StoredErection, TheTowersOwnTolerancesWinOverTheDefaults) {
  StoredTower t;
  for (std::size_t k = 0; k < 4; ++k) t.addSegmentScan(k, true);
  ErectionDefaults defaults;
  defaults.tolerances.verticality_ratio = 1e6;  // 1/1e6: nothing passes
  EXPECT_FALSE(erectStoredTower(t.store, "T1", defaults).erection.pass);
  storage::TowerErectionRow own;
  own.verticality_mm = 1000.0;
  own.corner_step_mm = 100.0;
  own.min_contact_ratio = 0.0;
  own.max_shim_mm = 2.5;
  t.store.setTowerErection("T1", own);
  const TowerErection got = erectStoredTower(t.store, "T1", defaults);
  EXPECT_EQ(got.settings.tolerances.verticality_mm, 1000.0);
  EXPECT_EQ(got.settings.corrections.max_shim_mm, 2.5);
  for (const auto& j : got.erection.joints) EXPECT_EQ(j.at->limit_mm, 1000.0);
  EXPECT_TRUE(got.erection.pass);
}

TEST(StoredErection, NoTowerOrTooFewOrderedSegmentsIsAnError) {
  StoredTower t;
  try {
    (void)erectStoredTower(t.store, "nope", {});
    ADD_FAILURE() << "an unknown tower was erected";
  } catch (const engine::Error& e) {
    EXPECT_EQ(e.kind(), engine::ErrorKind::NotFound);
  }
  t.addSegmentScan(0, true);
  EXPECT_THROW((void)erectStoredTower(t.store, "T1", {}), engine::Error);
}

}  // namespace
}  // namespace towerscan::service
