#include "storage/ResumableUploads.h"

#include "storage/ScanFiles.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::storage {
namespace {

// SHA-256 of "abcdef".
constexpr const char* kAbcdef = "bef57ec7f53a6d40beb640a780a639c83bc29ac8a9816f1fc6c5c6dcd93c4721";

TEST(ResumableUploadsTest, CommittedBytesSurviveAReloadAndUncommittedOnesDoNot) {
  testing::TempDir dir;
  DataDir data(dir.path() / "var");
  std::string id;
  {
    ResumableUploads uploads(data, 3600);
    const ResumableInfo info = uploads.create(6, "tower VDE=", "key-1");
    id = info.id;
    EXPECT_EQ(info.idempotency_key, "key-1");
    auto lease = uploads.acquire(id);
    ASSERT_TRUE(lease);
    EXPECT_FALSE(uploads.acquire(id)) << "two writers of one upload";
    lease->open();
    lease->write("abc", 3);
    lease->commit();
    lease->write("XY", 2);  // never committed: a crash now loses it
    EXPECT_EQ(lease->pending(), 2u);
  }
  ResumableUploads reloaded(data, 3600);
  const auto info = reloaded.find(id);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->offset, 3u);
  EXPECT_EQ(info->metadata, "tower VDE=");
  ASSERT_TRUE(reloaded.findByKey("key-1"));
  auto lease = reloaded.acquire(id);
  ASSERT_TRUE(lease);
  lease->open();
  lease->write("zz", 2);
  lease->discard();  // a chunk whose checksum failed
  lease->write("def", 3);
  lease->commit();
  EXPECT_EQ(lease->sha256(), kAbcdef);
  EXPECT_EQ(testing::readFile(reloaded.partPath(id)), "abcdef");
}

TEST(ResumableUploadsTest, TornRecordsAndStrayFilesAreRemovedAtLoad) {
  testing::TempDir dir;
  DataDir data(dir.path() / "var");
  const auto folder = dir.path() / "var" / "resumable";
  std::string kept;
  {
    ResumableUploads uploads(data, 3600);
    kept = uploads.create(10, "", std::nullopt).id;
    EXPECT_EQ(uploads.find(kept)->idempotency_key, "tus:" + kept);
  }
  const std::string stray(32, 'a');
  testing::writeFile(folder / (stray + ".part"), "no record");
  testing::writeFile(folder / (stray + ".tmp"), "length=1");
  const std::string torn(32, 'b');
  testing::writeFile(folder / (torn + ".info"), "length=10\noffset=");
  ResumableUploads uploads(data, 3600);
  EXPECT_TRUE(uploads.find(kept));
  EXPECT_FALSE(uploads.find(torn));
  EXPECT_FALSE(std::filesystem::exists(folder / (stray + ".part")));
  EXPECT_FALSE(std::filesystem::exists(folder / (stray + ".tmp")));
  EXPECT_FALSE(std::filesystem::exists(folder / (torn + ".info")));
  EXPECT_EQ(uploads.reservedBytes(), 10u);
}

TEST(ResumableUploadsTest, ExpiredUploadsAreSweptUnlessHeld) {
  testing::TempDir dir;
  DataDir data(dir.path() / "var");
  ResumableUploads uploads(data, 0);  // expired as soon as made
  const std::string free = uploads.create(5, "", std::nullopt).id;
  const std::string held = uploads.create(5, "", std::nullopt).id;
  {
    auto lease = uploads.acquire(held);
    ASSERT_TRUE(lease);
    EXPECT_EQ(uploads.sweep(), 1);
    EXPECT_FALSE(uploads.find(free));
    EXPECT_FALSE(std::filesystem::exists(uploads.partPath(free)));
    EXPECT_FALSE(uploads.remove(held)) << "removed while a request writes it";
  }
  EXPECT_EQ(uploads.sweep(), 1);
  EXPECT_FALSE(uploads.find(held));
}

TEST(ResumableUploadsTest, ChunkDigestsAreSha1AndSha256) {
  ChunkDigest sha1("sha1");
  sha1.update("abc", 3);
  EXPECT_EQ(sha1.finish().size(), 20u);
  ChunkDigest sha256("sha256");
  sha256.update("abcdef", 6);
  EXPECT_EQ(sha256.finish().size(), 32u);
  EXPECT_THROW(ChunkDigest("md5"), std::invalid_argument);
}

}  // namespace
}  // namespace towerscan::storage
