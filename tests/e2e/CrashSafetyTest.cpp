// Crash safety of `towerscan serve`: kill -9 during heavy database writes, and a disk that
// fills up during an upload (a real tmpfs, or a file-size limit on the server process).
// Kill -9 mid-upload and mid-job are in ServiceTest.

#include "storage/Database.h"
#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <sys/mount.h>
#include <sys/resource.h>
#include <atomic>
#include <csignal>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "crash-token-51c2";

// A small text scan: its job fails or succeeds quickly, so jobs write to the database too.
std::string smallScan(int seed) {
  std::string xyz;
  for (int i = 0; i < 400; ++i) {
    xyz += std::to_string(i % 20 + seed) + " " + std::to_string(i / 20) + " 0\n";
  }
  return xyz;
}

std::string integrityCheck(const std::filesystem::path& db_path) {
  storage::Database db(db_path.string());
  storage::Statement s(db, "PRAGMA integrity_check");
  std::string result;
  while (s.step()) result += s.text(0);
  return result;
}

// The rows' files, resolved as the server does: relative to the data dir.
std::set<std::string> scanFilesInDatabase(const TestDatabase& database,
                                          const std::filesystem::path& data) {
  std::set<std::string> paths;
  for (const std::string& path : database.column("SELECT file_path FROM scans")) {
    paths.insert((data / path).lexically_normal().string());
  }
  return paths;
}

std::set<std::string> filesIn(const std::filesystem::path& folder) {
  std::set<std::string> paths;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    paths.insert(entry.path().lexically_normal().string());
  }
  return paths;
}

struct CrashSafetyTest : BackendTest {
  // The server closes a refused upload's connection while the client still writes.
  void SetUp() override {
    BackendTest::SetUp();
    std::signal(SIGPIPE, SIG_IGN);
  }
};
// SQLite's own failures: its file, its disk.
struct CrashSafetySqliteTest : CrashSafetyTest {};

TEST_P(CrashSafetyTest, KilledDuringHeavyWritesTheDatabaseOpensCleanlyAndIsIntact) {
  std::set<std::int64_t> answered;  // scans whose 202 reached a client before the kill
  for (int round = 0; round < 2; ++round) {
    ServerProcess server(data, kToken, {"--workers", "2", "--max-concurrent-uploads", "16"});
    std::atomic<bool> stop{false};
    std::atomic<int> accepted{0};
    std::mutex mutex;
    std::vector<std::thread> writers;
    for (int t = 0; t < 8; ++t) {
      writers.emplace_back([&, t] {
        auto client = server.client();
        client.set_read_timeout(5, 0);
        std::int64_t previous = 0;
        for (int i = 0; !stop; ++i) {
          const std::string query = "tower=T" + std::to_string(round) + "&segment=S" +
                                    std::to_string(t) + "-" + std::to_string(i) +
                                    "&units=mm&order=" + std::to_string(i);
          auto res = client.Put("/api/v1/scans?" + query, smallScan(t), "text/plain");
          if (!res) continue;
          if (res->status != 202) continue;
          const auto doc = json::parse(res->body, nullptr, false);
          if (!doc.is_object()) continue;
          const std::int64_t scan = doc.value("scan_id", std::int64_t{0});
          {
            std::lock_guard lock(mutex);
            answered.insert(scan);
          }
          ++accepted;
          if (previous > 0) {
            const json check = {{"upper_scan", previous}, {"lower_scan", scan}};
            (void)client.Post("/api/v1/assembly-checks", check.dump(), "application/json");
          }
          previous = scan;
        }
      });
    }
    // Kill once the writes are well under way, at a moment the test does not choose.
    for (int i = 0; i < 1000 && accepted < 25 * (round + 1); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(37 * (round + 1)));
    server.kill9();
    stop = true;
    for (auto& w : writers) w.join();
    EXPECT_GT(accepted, 0) << server.log();
    if (sqlite()) {
      EXPECT_EQ(integrityCheck(data / "towerscan.db"), "ok") << "after kill " << round;
    }
  }

  // The restarted server cleans up: no partial uploads, each scan row has its file and
  // each file its row, and every upload that was answered 202 is still there.
  ServerProcess again(data, kToken, {"--workers", "2"});
  auto client = again.client();
  auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
  EXPECT_EQ(scanFilesInDatabase(database, data), filesIn(data / "scans"));
  for (const std::int64_t scan : answered) {
    auto res = client.Get("/api/v1/scans/" + std::to_string(scan));
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << "scan " << scan << " was answered 202 but is gone";
  }
  EXPECT_EQ(database.rows("jobs"), database.rows("scans"));
  EXPECT_EQ(again.terminate(), 0) << again.log();
  if (sqlite()) {
    EXPECT_EQ(integrityCheck(data / "towerscan.db"), "ok");
  }
}

// Streams `bytes` of scan text with chunked encoding, so no Content-Length lets the server
// refuse it before the disk fills.
httplib::Result uploadChunked(httplib::Client& client, std::size_t bytes) {
  return client.Put(
      "/api/v1/scans?tower=T&segment=S&units=mm",
      [bytes](std::size_t offset, httplib::DataSink& sink) {
        if (offset >= bytes) {
          sink.done();
          return true;
        }
        const std::string lines(std::min<std::size_t>(1 << 20, bytes - offset), '1');
        std::string text = lines;
        for (std::size_t i = 5; i < text.size(); i += 6) text[i] = '\n';
        return sink.write(text.data(), text.size());
      },
      "text/plain");
}

// After a failed upload on a full disk: a 507 problem, no partial file, no scan row, the
// server up, and a small upload accepted once the space is back (and SQLite's file intact).
void expectDiskFullHandled(ServerProcess& server, const std::filesystem::path& data, bool sqlite,
                           const httplib::Result& res) {
  ASSERT_TRUE(res) << httplib::to_string(res.error()) << "\n" << server.log();
  EXPECT_EQ(res->status, 507) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_TRUE(server.alive());
  EXPECT_TRUE(std::filesystem::is_empty(data / "uploads"));
  EXPECT_TRUE(std::filesystem::is_empty(data / "scans"));
  auto client = server.client();
  EXPECT_EQ(body(client.Get("/api/v1/jobs"))["total"], 0);
  auto small = client.Put("/api/v1/scans?tower=T&segment=S&units=mm", smallScan(1), "text/plain");
  ASSERT_TRUE(small);
  EXPECT_EQ(small->status, 202) << small->body;
  EXPECT_EQ(server.terminate(), 0) << server.log();
  if (sqlite) {
    EXPECT_EQ(integrityCheck(data / "towerscan.db"), "ok");
  }
}

// A tmpfs mounted for the test, unmounted (lazily) at the end.
class SmallDisk {
 public:
  SmallDisk(const std::filesystem::path& where, const std::string& size) : where_(where) {
    std::filesystem::create_directories(where_);
    const std::string options = "size=" + size + ",mode=0700";
    mounted_ = ::mount("tmpfs", where_.c_str(), "tmpfs", 0, options.c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(where_.c_str(), MNT_DETACH);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  [[nodiscard]] bool mounted() const { return mounted_; }

 private:
  std::filesystem::path where_;
  bool mounted_ = false;
};

TEST_P(CrashSafetyTest, AFullDiskDuringAnUploadAnswers507AndLeavesNothing) {
  // The data dir is the mount itself; the server's logs go to its parent, off the disk.
  const auto disk = dir / "disk";
  SmallDisk small(disk, "24m");
  if (!small.mounted()) {
    GTEST_SKIP() << "cannot mount a tmpfs here (needs root); the file-size-limit test covers "
                    "the write failure";
  }
  ServerProcess server(disk, kToken, {"--min-free-bytes", "0"});
  auto client = server.client();
  expectDiskFullHandled(server, disk, sqlite(), uploadChunked(client, std::size_t{64} << 20));
}

TEST_P(CrashSafetySqliteTest, AFullDatabaseDiskDuringAnUploadAnswers507AndLeavesNothing) {
  const auto disk = dir / "disk";
  SmallDisk small(disk, "4m");
  if (!small.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  ServerProcess server(disk, kToken, {"--min-free-bytes", "0", "--workers", "1"});
  // Fill the disk, then free one page: the upload's file fits, the database's next write
  // (SQLITE_FULL) does not.
  const auto filler = disk / "filler";
  {
    std::ofstream out(filler, std::ios::binary);
    const std::string page(4096, '\0');
    while (out.write(page.data(), page.size()) && out.flush()) {
    }
  }
  std::filesystem::resize_file(filler, std::filesystem::file_size(filler) - 4096);
  auto client = server.client();
  auto res = client.Put("/api/v1/scans?tower=T&segment=S&units=mm", smallScan(1), "text/plain");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 507) << res->body;
  EXPECT_NE(res->body.find("database"), std::string::npos) << res->body;
  EXPECT_TRUE(std::filesystem::is_empty(disk / "scans"));
  EXPECT_NE(server.log().find("[warning] request"), std::string::npos) << server.log();
  std::filesystem::remove(filler);
  auto again = client.Put("/api/v1/scans?tower=T&segment=S&units=mm", smallScan(1), "text/plain");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 202) << again->body;
}

TEST_P(CrashSafetyTest, AFileSizeLimitDuringAnUploadAnswers507AndLeavesNothing) {
  // RLIMIT_FSIZE makes the server's writes fail with EFBIG past 8 MB, as a full disk would.
  ServerProcess server(data, kToken, {"--min-free-bytes", "0"});
  const rlimit limit{8 << 20, 8 << 20};
  ASSERT_EQ(::prlimit(server.pid(), RLIMIT_FSIZE, &limit, nullptr), 0);
  auto client = server.client();
  expectDiskFullHandled(server, data, sqlite(), uploadChunked(client, std::size_t{32} << 20));
}

INSTANTIATE_TEST_SUITE_P(Backends, CrashSafetyTest, bothBackends(), backendName);
INSTANTIATE_TEST_SUITE_P(Sqlite, CrashSafetySqliteTest, ::testing::Values(storage::Backend::Sqlite),
                         backendName);

}  // namespace
}  // namespace towerscan::testing
