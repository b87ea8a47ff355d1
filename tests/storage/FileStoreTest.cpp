// The FileStore interface, run against each backend (today the shared directory), and what
// is particular to the shared directory: its staged names, the sweep of abandoned staging
// files, and keys that resolve in any copy of the folder.

#include "storage/FileStore.h"

#include "storage/ScanFiles.h"
#include "storage/SharedDirStore.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <functional>

namespace towerscan::storage {
namespace {

// A backend under test: makes a store in a fresh folder.
struct Backend {
  std::string name;
  std::function<std::unique_ptr<FileStore>(const std::filesystem::path&)> make;
};

void PrintTo(const Backend& backend, std::ostream* out) {
  *out << backend.name;
}

struct FileStoreTest : ::testing::TestWithParam<Backend> {
  testing::TempDir dir;
  std::unique_ptr<FileStore> store = GetParam().make(dir.path());

  // A finished upload of `bytes`.
  std::unique_ptr<UploadFile> upload(const std::string& bytes) {
    auto file = std::make_unique<UploadFile>(*store);
    file->write(bytes.data(), bytes.size());
    file->finish();
    return file;
  }
  std::string readKey(const std::string& key) const {
    return testing::readFile(store->open(key)->path());
  }
};

// A finished resumable upload's part file becomes a scan file without a copy; after a fault
// it goes back to its part file, and a refused one is removed.
TEST_P(FileStoreTest, AnAdoptedFileIsPlacedMovedBackOrRemoved) {
  const std::filesystem::path part = dir.path() / "upload.part";
  testing::writeFile(part, "xyz");
  {
    UploadFile file(store->adopt(part), 3, "precomputed");
    file.finish();  // adopted files are finished already
    EXPECT_EQ(file.sha256(), "precomputed");
    file.place(scanKey(3, "ply"));
    EXPECT_FALSE(std::filesystem::exists(part));
    EXPECT_EQ(readKey(scanKey(3, "ply")), "xyz");
    file.moveTo(part);
  }
  EXPECT_EQ(testing::readFile(part), "xyz") << "moved back and kept";
  EXPECT_TRUE(store->keys().empty());
  { UploadFile refused(store->adopt(part), 3, "precomputed"); }
  EXPECT_FALSE(std::filesystem::exists(part)) << "neither placed nor kept";
}

TEST_P(FileStoreTest, AnUploadIsHashedPlacedUnderItsKeyAndKept) {
  const std::string key = scanKey(12, "ply");
  {
    UploadFile file(*store);
    file.write("ab", 2);
    file.write("c", 1);
    file.finish();
    EXPECT_EQ(file.size(), 3u);
    EXPECT_EQ(file.sha256(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(file.head(), "abc");
    EXPECT_EQ(testing::readFile(file.path()), "abc") << "readable before it is placed";
    EXPECT_TRUE(store->keys().empty()) << "staged files have no key";
    file.place(key);
    file.keep();
  }
  EXPECT_EQ(readKey(key), "abc");
  EXPECT_EQ(store->keys(), std::vector<std::string>{key});
}

TEST_P(FileStoreTest, AnUnkeptUploadLeavesNothingStagedOrPlaced) {
  { (void)upload("1 2 3\n"); }
  {
    auto file = upload("1 2 3\n");
    file->place(scanKey(3, "xyz"));
  }
  EXPECT_TRUE(store->keys().empty());
  EXPECT_EQ(store->removeAbandonedStaging(), 0);
}

TEST_P(FileStoreTest, RemoveSaysWhetherThereWasAFile) {
  auto file = upload("ply");
  file->place(scanKey(4, "ply"));
  file->keep();
  EXPECT_TRUE(store->remove(scanKey(4, "ply")));
  EXPECT_FALSE(store->remove(scanKey(4, "ply")));
  EXPECT_TRUE(store->keys().empty());
}

TEST_P(FileStoreTest, TheOrphanSweepRemovesOnlyFilesOfScansWithoutARow) {
  for (const char* extension : {"ply", "s2.ply"}) {
    auto file = upload("kept");
    file->place(scanKey(1, extension));
    file->keep();
  }
  auto orphan = upload("orphan");
  orphan->place(scanKey(2, "ply"));
  orphan->keep();
  EXPECT_EQ(removeOrphanScans(*store, {1}), 1);
  auto keys = store->keys();
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, (std::vector<std::string>{"scans/1.ply", "scans/1.s2.ply"}));
  EXPECT_EQ(readKey("scans/1.s2.ply"), "kept");
  EXPECT_EQ(removeOrphanScans(*store, {1}), 0);
}

TEST_P(FileStoreTest, TheHeadKeepsOnlyTheFirstBytes) {
  UploadFile file(*store);
  const std::string block(40000, 'x');
  file.write(block.data(), block.size());
  file.write(block.data(), block.size());
  file.finish();
  EXPECT_EQ(file.head().size(), 64u * 1024u);
  EXPECT_EQ(file.size(), 80000u);
  EXPECT_EQ(testing::readFile(file.path()).size(), 80000u);
}

std::string backendName(const ::testing::TestParamInfo<Backend>& param) {
  return param.param.name;
}

INSTANTIATE_TEST_SUITE_P(Backends, FileStoreTest,
                         ::testing::Values(Backend{"SharedDir",
                                                   [](const std::filesystem::path& root) {
                                                     return std::make_unique<SharedDirStore>(root);
                                                   }}),
                         backendName);

TEST(FileStoreKeys, NameTheScanTheyBelongTo) {
  EXPECT_EQ(scanKey(7, "s2.ply"), "scans/7.s2.ply");
  EXPECT_EQ(scanIdOfKey("scans/7.s2.ply"), 7);
  EXPECT_EQ(scanIdOfKey("scans/12.ply"), 12);
  EXPECT_EQ(scanIdOfKey("scans/notes.txt"), std::nullopt);
  EXPECT_EQ(scanIdOfKey("scans/7"), std::nullopt);
  EXPECT_EQ(scanIdOfKey("other/7.ply"), std::nullopt);
}

TEST(SharedDirStoreTest, StagesUnderANameOfThisHostAndProcess) {
  testing::TempDir dir;
  const SharedDirStore store(dir / "var");
  UploadFile file(store);
  EXPECT_EQ(file.path().parent_path(), store.uploadsDir());
  const std::string name = file.path().filename().string();
  EXPECT_EQ(name.rfind(stagingPrefix(), 0), 0u) << name;
  std::string pid = std::to_string(::getpid());
  EXPECT_NE(stagingPrefix().find(pid.insert(0, 1, '.').append(1, '.')), std::string::npos);
  EXPECT_EQ(file.path().extension(), ".part");
}

TEST(SharedDirStoreTest, KeysResolveInAnyCopyOfTheFolder) {
  testing::TempDir dir;
  const SharedDirStore store(dir / "moved");
  EXPECT_EQ(store.resolve("scans/7.ply"), store.scansDir() / "7.ply");
  // A row written before keys were relative still finds its file in this folder.
  EXPECT_EQ(store.resolve("./old/place/scans/7.ply"), store.scansDir() / "7.ply");
  EXPECT_EQ(store.open("scans/7.ply")->path(), store.scansDir() / "7.ply");
}

TEST(SharedDirStoreTest, TheStartSweepRemovesOnlyThisHostsAbandonedStaging) {
  testing::TempDir dir;
  const SharedDirStore store(dir.path());
  const std::string host = stagingPrefix().substr(0, stagingPrefix().find('.'));
  // A process of this host that has exited: its pid is free.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const auto part = [&](const std::string& name) { return store.uploadsDir() / name; };
  testing::writeFile(part(host + "." + std::to_string(child) + ".aa.part"), "dead process");
  testing::writeFile(part(stagingPrefix() + "bb.part"), "this pid's previous run");
  testing::writeFile(part("0123abcd.part"), "before names carried a host");
  testing::writeFile(part(host + "." + std::to_string(::getppid()) + ".cc.part"), "alive");
  testing::writeFile(part("other-node.1.dd.part"), "another node's upload");
  testing::writeFile(part("notes.txt"), "not staging");
  EXPECT_EQ(store.removeAbandonedStaging(), 3);
  std::vector<std::string> left;
  for (const auto& entry : std::filesystem::directory_iterator(store.uploadsDir())) {
    left.push_back(entry.path().filename().string());
  }
  std::sort(left.begin(), left.end());
  std::vector<std::string> expected = {host + "." + std::to_string(::getppid()) + ".cc.part",
                                       "notes.txt", "other-node.1.dd.part"};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(left, expected);
}

TEST(SharedDirStoreTest, AFullDiskIsAFileErrorThatSaysSo) {
  EXPECT_TRUE(FileError("write", ENOSPC).noSpace());
  EXPECT_TRUE(FileError("write", EDQUOT).noSpace());
  EXPECT_FALSE(FileError("write", EACCES).noSpace());
}

}  // namespace
}  // namespace towerscan::storage
