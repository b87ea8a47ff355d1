#include "engine/registration/Stations.h"

#include "engine/core/Error.h"
#include "engine/io/E57Writer.h"
#include "engine/io/PlyWriter.h"
#include "engine/io/PtxWriter.h"
#include "engine/pipeline/Analyze.h"
#include "engine/synth/SegmentSynth.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <numbers>
#include <optional>
#include <random>

namespace towerscan::engine {
namespace {

using testing::TempDir;

// The files' numbers as mm, whatever their formats' own units (PTX: metres).
StationsParams millimetres() {
  StationsParams params;
  params.units = Units::Millimetres;
  return params;
}

TEST(RigidTransform, AcceptsARotationAndScalesTheTranslation) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(1.0, 2.0, 3.0);
  const Eigen::Isometry3d t = rigidTransform(m, 1000.0, "station 1");
  EXPECT_TRUE(t.translation().isApprox(Eigen::Vector3d(1000.0, 2000.0, 3000.0)));
  EXPECT_TRUE(t.linear().isApprox(m.topLeftCorner<3, 3>()));
}

TEST(RigidTransform, RefusesScalingReflectionAndABadLastRow) {
  const auto message = [](const Eigen::Matrix4d& m) {
    try {
      (void)rigidTransform(m, 1.0, "station 2 (b.ply)");
    } catch (const Error& e) {
      EXPECT_EQ(e.stage(), "registration");
      return std::string(e.message());
    }
    return std::string("no error");
  };
  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled(0, 0) = 1.01;
  EXPECT_NE(message(scaled).find("not rigid"), std::string::npos);
  EXPECT_NE(message(scaled).find("station 2 (b.ply)"), std::string::npos);
  Eigen::Matrix4d mirror = Eigen::Matrix4d::Identity();
  mirror(2, 2) = -1.0;
  EXPECT_NE(message(mirror).find("reflection"), std::string::npos);
  Eigen::Matrix4d row = Eigen::Matrix4d::Identity();
  row(3, 0) = 5.0;
  EXPECT_NE(message(row).find("last row"), std::string::npos);
}

TEST(ReadStations, MergesFilesWithTheirTransformsAndStationIndices) {
  const TempDir dir;
  Cloud a;
  a.points = {{0, 0, 0}, {1, 0, 0}};
  Cloud b;
  b.points = {{0, 0, 0}};
  writePly(dir / "a.ply", a);
  writePly(dir / "b.ply", b);
  Eigen::Matrix4d shift = Eigen::Matrix4d::Identity();
  shift(0, 3) = 2.0;  // metres
  StationsParams params;
  params.units = Units::Metres;
  const StationsScan scan = readStations({{dir / "a.ply", "a.ply", std::nullopt, std::nullopt},
                                          {dir / "b.ply", "b.ply", std::nullopt, shift}},
                                         params);
  ASSERT_EQ(scan.data.cloud.size(), 3U);
  ASSERT_EQ(scan.stations.size(), 2U);
  EXPECT_EQ(scan.data.stations, 2U);
  EXPECT_EQ(scan.data.cloud.station, (std::vector<std::uint16_t>{0, 0, 1}));
  EXPECT_NEAR(scan.data.cloud.world(2).x(), 2000.0, 1e-3);
  EXPECT_NEAR(scan.data.cloud.world(1).x(), 1000.0, 1e-3);
  EXPECT_EQ(scan.stations[1].points, 1U);
  EXPECT_NEAR(scan.stations[1].transform.translation().x(), 2000.0, 1e-9);
  EXPECT_FALSE(scan.registration.has_value());
}

TEST(ReadStations, NamesTheFileWithABadTransformOrAMissingFile) {
  const TempDir dir;
  Cloud a;
  a.points = {{0, 0, 0}};
  writePly(dir / "a.ply", a);
  Eigen::Matrix4d shear = Eigen::Matrix4d::Identity();
  shear(0, 1) = 0.2;
  try {
    (void)readStations({{dir / "a.ply", "a.ply", std::nullopt, shear}}, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("station file 1 (a.ply)"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)readStations({}, {}), Error);
  EXPECT_THROW((void)readStations({{dir / "missing.ply", "", std::nullopt, std::nullopt}}, {}),
               Error);
}

TEST(ReadStations, ScannerPositionsFollowTheFileTransform) {
  const TempDir dir;
  PtxStation station;
  station.cloud.points = {{1000, 0, 0}, {0, 1000, 0}};
  station.station_to_common = Eigen::Translation3d(5000, 0, 0) *
                              Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
  writePtx(dir / "a.ptx", {station}, Units::Millimetres);
  Cloud plain;
  plain.points = {{0, 0, 0}};
  writePly(dir / "b.ply", plain);
  Eigen::Matrix4d lift = Eigen::Matrix4d::Identity();
  lift(2, 3) = 300.0;
  const StationsScan with_ply = readStations(
      {{dir / "a.ptx", "a.ptx", std::nullopt, lift}, {dir / "b.ply", "b.ply", std::nullopt, {}}},
      millimetres());
  ASSERT_EQ(with_ply.stations.size(), 2U);
  ASSERT_TRUE(with_ply.stations[0].origin_mm.has_value());
  EXPECT_LT((*with_ply.stations[0].origin_mm - Eigen::Vector3d(5000, 0, 300)).norm(), 1e-9);
  EXPECT_FALSE(with_ply.stations[1].origin_mm.has_value());
  // One station without a position: the scan has none (ICP would get no viewpoints).
  EXPECT_TRUE(with_ply.data.station_origins_mm.empty());

  const StationsScan alone =
      readStations({{dir / "a.ptx", "a.ptx", std::nullopt, lift}}, millimetres());
  ASSERT_EQ(alone.data.station_origins_mm.size(), 1U);
  EXPECT_LT((alone.data.station_origins_mm[0] - Eigen::Vector3d(5000, 0, 300)).norm(), 1e-9);
}

// The accuracy check of issue 8: each of the 4 stations as its own PTX file in metres (with
// its station-to-scan transform) gives the corners of the merged PLY scan within 0.5 mm.
class StationFilesAccuracy : public ::testing::TestWithParam<bool> {};

TEST_P(StationFilesAccuracy, FourPtxStationsInMetresGiveTheMergedPlyCorners) {
  const bool upper = GetParam();
  SynthParams synth;
  synth.points = 300'000;
  synth.seed = 1;
  synth.offset_mm = {2.5e6, 1.1e6, 3.0e4};
  synth.threads = 2;
  const SynthPair pair = synthesizePair(synth);
  const SynthScan& scan = upper ? pair.upper : pair.lower;
  const TempDir dir;
  writePly(dir / "merged.ply", scan.cloud);
  std::vector<StationFile> files;
  const std::vector<PtxStation> stations = ptxStations(scan);
  ASSERT_EQ(stations.size(), 4U);
  for (std::size_t s = 0; s < stations.size(); ++s) {
    const auto path = dir / ("station" + std::to_string(s + 1) + ".ptx");
    writePtx(path, {stations[s]}, Units::Metres);
    files.push_back({path, path.filename().string(), std::nullopt, std::nullopt});
  }
  StationsParams read;
  read.units = Units::Metres;
  const StationsScan merged = readStations(files, read);
  EXPECT_EQ(merged.data.cloud.size(), scan.cloud.size());
  EXPECT_EQ(merged.stations.size(), 4U);

  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis from_ptx = analyzeScan(merged.data.cloud, params, run);
  const ScanAnalysis from_ply = analyzeScan(readScan(dir / "merged.ply").cloud, params, run);
  const auto& a = upper ? from_ptx.upper : from_ptx.lower;
  const auto& b = upper ? from_ply.upper : from_ply.lower;
  ASSERT_TRUE(a.has_value());
  ASSERT_TRUE(b.has_value());
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_LT((a->corners[c].position_mm - b->corners[c].position_mm).norm(), 0.5)
        << "corner " << c;
  }
}

// The perturbed-station scenes: 300k points, 16 clutter objects instead of 6: at 300k points
// the slide of the station pairs along the long walls is fixed by what both pairs see
// (IcpTest.cpp, clutteredPair).
SynthScan clutteredUpperScan(std::uint64_t seed) {
  SynthParams synth;
  synth.points = 300'000;
  synth.seed = seed;
  synth.offset_mm = {2.5e6, 1.1e6, 3.0e4};
  synth.clutter_objects = 16;
  synth.threads = 2;
  return synthesizePair(synth).upper;
}

Eigen::Vector3d centreOf(const Cloud& cloud) {
  const Bounds bounds = boundsOf(cloud);
  return bounds.min_mm + 0.5 * bounds.extent_mm();
}

// A registration error of 20 mm and 0.2° about `centre`, in the scan frame, mm.
Eigen::Isometry3d registrationError(const Eigen::Vector3d& centre, const Eigen::Vector3d& shift,
                                    const Eigen::Vector3d& axis) {
  return Eigen::Translation3d(centre + 20.0 * shift.normalized()) *
         Eigen::AngleAxisd(0.2 * std::numbers::pi / 180.0, axis.normalized()) *
         Eigen::Translation3d(-centre);
}

// The same error in a random direction about a random axis.
Eigen::Isometry3d randomRegistrationError(const Eigen::Vector3d& centre, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d axis(unit(rng), unit(rng), unit(rng));
  const Eigen::Vector3d shift(unit(rng), unit(rng), unit(rng));
  return registrationError(centre, shift, axis);
}

// A station file's transform in the file's units, from a motion in mm.
Eigen::Matrix4d transformIn(const Eigen::Isometry3d& motion_mm, double mm_per_unit) {
  Eigen::Matrix4d m = motion_mm.matrix();
  m.topRightCorner<3, 1>() /= mm_per_unit;
  return m;
}

// ICP on 300k points, which are ~50 mm apart (IcpTest.cpp).
StationsParams icpOnSparseStations(Units units) {
  StationsParams read;
  read.units = units;
  read.register_icp = true;
  read.icp.leaf_mm = 40.0;
  read.icp.min_distance_mm = 80.0;
  read.icp.threads = 2;
  return read;
}

void expectSameUpperCorners(const Cloud& refined, const Cloud& reference) {
  AnalysisParams params;
  const Execution run{.threads = 2};
  const ScanAnalysis a = analyzeScan(refined, params, run);
  const ScanAnalysis b = analyzeScan(reference, params, run);
  ASSERT_TRUE(a.upper.has_value());
  ASSERT_TRUE(b.upper.has_value());
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_LT((a.upper->corners[c].position_mm - b.upper->corners[c].position_mm).norm(), 0.5)
        << "corner " << c;
  }
}

// The second half of issue 8's accuracy check: the same PTX files with the transforms of
// stations 2-4 wrong by 20 mm and 0.2° (about the scan centre), refined by ICP, which takes
// the scanner positions from the PTX headers.
TEST(PerturbedStationFiles, PtxStationsWithIcpGiveTheMergedPlyCorners) {
  const SynthScan scan = clutteredUpperScan(1);
  const TempDir dir;
  writePly(dir / "merged.ply", scan.cloud);
  const Eigen::Vector3d centre = centreOf(scan.cloud);
  std::mt19937_64 rng(21);
  std::vector<StationFile> files;
  const std::vector<PtxStation> stations = ptxStations(scan);
  for (std::size_t s = 0; s < stations.size(); ++s) {
    const auto path = dir / ("station" + std::to_string(s + 1) + ".ptx");
    writePtx(path, {stations[s]}, Units::Metres);
    std::optional<Eigen::Matrix4d> wrong;
    if (s > 0) wrong = transformIn(randomRegistrationError(centre, rng), 1000.0);
    files.push_back({path, path.filename().string(), std::nullopt, wrong});
  }
  const StationsScan merged = readStations(files, icpOnSparseStations(Units::Metres));
  ASSERT_TRUE(merged.registration.has_value());
  EXPECT_TRUE(merged.warnings.empty()) << merged.warnings.front();
  for (const auto& st : merged.stations) {
    ASSERT_TRUE(st.icp.has_value());
    if (st.index == 0) continue;
    EXPECT_TRUE(st.icp->applied) << st.index;
    EXPECT_GT(st.icp->correction_mm, 5.0) << st.index;
  }
  expectSameUpperCorners(merged.data.cloud, readScan(dir / "merged.ply").cloud);
}

// Two PTX files of two stations each: the scanner positions of every station in a file are
// read (a file's later stations follow its earlier ones' points), and the second file's
// 20 mm / 0.2° error moves both its stations.
TEST(PerturbedStationFiles, MultiStationPtxFilesWithIcpGiveTheMergedPlyCorners) {
  const SynthScan scan = clutteredUpperScan(2);
  const TempDir dir;
  const std::vector<PtxStation> stations = ptxStations(scan);
  ASSERT_EQ(stations.size(), 4U);
  writePtx(dir / "a.ptx", {stations[0], stations[1]}, Units::Metres);
  writePtx(dir / "b.ptx", {stations[2], stations[3]}, Units::Metres);
  const Eigen::Matrix4d wrong = transformIn(
      registrationError(centreOf(scan.cloud), {12.0, -14.0, 6.0}, {0.3, -0.8, 0.5}), 1000.0);
  const StationsScan merged = readStations({{dir / "a.ptx", "a.ptx", std::nullopt, std::nullopt},
                                            {dir / "b.ptx", "b.ptx", std::nullopt, wrong}},
                                           icpOnSparseStations(Units::Metres));
  ASSERT_EQ(merged.stations.size(), 4U);
  EXPECT_TRUE(merged.warnings.empty()) << merged.warnings.front();
  for (std::size_t s = 1; s < 4; ++s) {
    ASSERT_TRUE(merged.stations[s].icp.has_value());
    EXPECT_TRUE(merged.stations[s].icp->applied) << s;
  }
  EXPECT_GT(merged.stations[2].icp->correction_mm, 5.0);
  EXPECT_GT(merged.stations[3].icp->correction_mm, 5.0);
  expectSameUpperCorners(merged.data.cloud, scan.cloud);
}

// PerturbedStationFiles.PtxStationsWithIcpGiveTheMergedPlyCorners with E57 files: each
// station a data3D scan whose pose is its station-to-scan transform, so its translation is
// the scanner position ICP orients the normals toward.
TEST(PerturbedStationFiles, E57StationsWithIcpGiveTheTrueCorners) {
  const SynthScan scan = clutteredUpperScan(1);
  const TempDir dir;
  const Eigen::Vector3d centre = centreOf(scan.cloud);
  std::mt19937_64 rng(21);
  std::vector<StationFile> files;
  const std::vector<PtxStation> stations = ptxStations(scan);
  ASSERT_EQ(stations.size(), 4U);
  for (std::size_t s = 0; s < stations.size(); ++s) {
    E57Scan e57;
    e57.points_m.reserve(stations[s].cloud.size());
    for (std::size_t i = 0; i < stations[s].cloud.size(); ++i) {
      e57.points_m.push_back(stations[s].cloud.world(i) / 1000.0);
    }
    e57.rotation = Eigen::Quaterniond(stations[s].station_to_common.linear());
    e57.translation_m = stations[s].station_to_common.translation() / 1000.0;
    const auto path = dir / ("station" + std::to_string(s + 1) + ".e57");
    writeE57(path, {e57});
    std::optional<Eigen::Matrix4d> wrong;
    if (s > 0) wrong = randomRegistrationError(centre, rng).matrix();
    files.push_back({path, path.filename().string(), std::nullopt, wrong});
  }
  const StationsScan merged = readStations(files, icpOnSparseStations(Units::Millimetres));
  ASSERT_TRUE(merged.registration.has_value());
  EXPECT_EQ(merged.data.cloud.size(), scan.cloud.size());
  EXPECT_TRUE(merged.warnings.empty()) << merged.warnings.front();
  ASSERT_EQ(merged.stations.size(), 4U);
  for (std::size_t s = 0; s < 4; ++s) {
    const auto& st = merged.stations[s];
    ASSERT_TRUE(st.icp.has_value());
    ASSERT_TRUE(st.origin_mm.has_value());
    // Refined, each scanner is back where it stood (20-54 mm off without the viewpoints).
    EXPECT_LT((*st.origin_mm - stations[s].station_to_common.translation()).norm(), 1.0) << s;
    if (s == 0) continue;
    EXPECT_TRUE(st.icp->applied) << s;
    EXPECT_GT(st.icp->correction_mm, 5.0) << s;
  }
  expectSameUpperCorners(merged.data.cloud, scan.cloud);
}

INSTANTIATE_TEST_SUITE_P(Faces, StationFilesAccuracy, ::testing::Values(true, false),
                         [](const auto& test) { return test.param ? "Upper" : "Lower"; });

}  // namespace
}  // namespace towerscan::engine
