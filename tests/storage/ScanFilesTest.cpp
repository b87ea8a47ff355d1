#include "storage/ScanFiles.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::storage {
namespace {

TEST(ScanFilesTest, UploadIsHashedMovedAndKept) {
  testing::TempDir dir;
  DataDir data(dir.path() / "var");
  const auto destination = data.scanPath(12, "ply");
  {
    UploadFile upload(data);
    EXPECT_EQ(upload.path().parent_path(), data.uploadsDir());
    upload.write("ab", 2);
    upload.write("c", 1);
    upload.finish();
    EXPECT_EQ(upload.size(), 3u);
    EXPECT_EQ(upload.sha256(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(upload.head(), "abc");
    upload.moveTo(destination);
    upload.keep();
  }
  EXPECT_EQ(testing::readFile(destination), "abc");
  EXPECT_EQ(destination.filename(), "12.ply");
}

TEST(ScanFilesTest, AnUnkeptUploadLeavesNothing) {
  testing::TempDir dir;
  DataDir data(dir.path());
  std::filesystem::path moved = data.scanPath(3, "xyz");
  {
    UploadFile upload(data);
    upload.write("1 2 3\n", 6);
    upload.finish();
    upload.moveTo(moved);
  }
  EXPECT_FALSE(std::filesystem::exists(moved));
  EXPECT_TRUE(std::filesystem::is_empty(data.uploadsDir()));
}

TEST(ScanFilesTest, StartupRemovesPartialUploadsAndOrphans) {
  testing::TempDir dir;
  DataDir data(dir.path());
  testing::writeFile(data.uploadsDir() / "dead.part", "half");
  testing::writeFile(data.scansDir() / "1.ply", "kept");
  testing::writeFile(data.scansDir() / "1.s2.ply", "kept station");
  testing::writeFile(data.scansDir() / "2.ply", "orphan");
  testing::writeFile(data.scansDir() / "notes.txt", "not ours");
  EXPECT_EQ(data.removePartialUploads(), 1);
  EXPECT_EQ(data.removeOrphanScans({1}), 1);
  EXPECT_TRUE(std::filesystem::exists(data.scansDir() / "1.ply"));
  EXPECT_TRUE(std::filesystem::exists(data.scansDir() / "1.s2.ply"));
  EXPECT_TRUE(std::filesystem::exists(data.scansDir() / "notes.txt"));
  EXPECT_FALSE(std::filesystem::exists(data.scansDir() / "2.ply"));
  EXPECT_TRUE(std::filesystem::is_empty(data.uploadsDir()));
}

TEST(ScanFilesTest, StoredPathsAreRelativeAndResolveInAnyCopyOfTheFolder) {
  testing::TempDir dir;
  const DataDir data(dir / "moved");
  EXPECT_EQ(DataDir::storedScanPath(7, "s2.ply"), "scans/7.s2.ply");
  EXPECT_EQ(data.resolve("scans/7.ply"), data.scansDir() / "7.ply");
  // A row written before paths were relative still finds its file in this folder.
  EXPECT_EQ(data.resolve("./old/place/scans/7.ply"), data.scansDir() / "7.ply");
}

TEST(ScanFilesTest, HeadKeepsOnlyTheFirstBytes) {
  testing::TempDir dir;
  DataDir data(dir.path());
  UploadFile upload(data);
  const std::string block(40000, 'x');
  upload.write(block.data(), block.size());
  upload.write(block.data(), block.size());
  EXPECT_EQ(upload.head().size(), 64u * 1024u);
  EXPECT_EQ(upload.size(), 80000u);
}

}  // namespace
}  // namespace towerscan::storage
