// The data folder against the real `towerscan serve`: reached by another path (relative,
// absolute, a symlink, a restored copy) it keeps every scan file and its jobs still read
// them; a second server on it, or a server whose port is taken, exits before touching it.

#include "storage/Connection.h"
#include "storage/SharedDirStore.h"
#include "storage/Store.h"
#include "tests/e2e/BackendTest.h"
#include "tests/e2e/ServerProcess.h"
#include "tests/support/StoreSupport.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <csignal>
#include <set>

namespace towerscan::testing {
namespace {

using nlohmann::json;
const std::string kToken = "folder-token-51c2";

// A grid of points with no end faces: its job fails fast with the analysis's own reason,
// which it can only give after reading the file.
std::string flatScan(int seed) {
  std::string xyz;
  for (int i = 0; i < 2000; ++i) {
    xyz += std::to_string(i % 50 + seed) + " " + std::to_string(i / 50) + " 0\n";
  }
  return xyz;
}

std::set<std::string> namesIn(const std::filesystem::path& folder) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    names.insert(entry.path().filename().string());
  }
  return names;
}

struct DataFolderTest : BackendTest {
  // Two analysed (failed) scans; returns their job documents.
  std::vector<json> uploadTwo(ServerProcess& server) {
    auto client = server.client();
    std::vector<json> jobs;
    for (int i = 0; i < 2; ++i) {
      auto res = client.Put("/api/v1/scans?tower=T&segment=S" + std::to_string(i) + "&units=mm",
                            flatScan(i), "text/plain");
      EXPECT_TRUE(res && res->status == 202) << (res ? res->body : "no answer");
      if (!res) continue;
      jobs.push_back(waitForJob(client, json::parse(res->body)["job_id"]));
    }
    return jobs;
  }

  // The scans' files are all there, and retrying a job reads its file again: it fails with
  // the same analysis reason, not a missing file.
  void expectScansIntact(ServerProcess& server, const std::vector<json>& jobs,
                         const std::set<std::string>& files, const std::filesystem::path& folder) {
    EXPECT_EQ(namesIn(folder / "scans"), files);
    EXPECT_EQ(server.log().find("without a database row"), std::string::npos) << server.log();
    auto client = server.client();
    for (const json& job : jobs) {
      const std::string id = std::to_string(job["id"].get<std::int64_t>());
      auto retry = client.Post("/api/v1/jobs/" + id + "/retry");
      ASSERT_TRUE(retry);
      ASSERT_EQ(retry->status, 202) << retry->body;
      const json again = waitForJob(client, job["id"]);
      EXPECT_EQ(again["state"], "failed");
      EXPECT_EQ(again["error"], job["error"]) << "the retry must read the same file";
    }
  }
};

TEST_P(DataFolderTest, TheSameFolderWrittenRelativeAbsoluteOrThroughASymlinkKeepsItsScans) {
  const auto relative = std::filesystem::relative(data, std::filesystem::current_path());
  std::vector<json> jobs;
  std::set<std::string> files;
  {
    ServerProcess server(relative, kToken, {"--workers", "1"});
    jobs = uploadTwo(server);
    ASSERT_EQ(jobs.size(), 2U);
    EXPECT_EQ(jobs[0]["state"], "failed");
    files = namesIn(data / "scans");
    ASSERT_EQ(files.size(), 2U);
  }
  EXPECT_EQ(database.column("SELECT file_path FROM scans ORDER BY id").at(0), "scans/1.xyz")
      << "stored relative to the data folder";
  {
    ServerProcess server(std::filesystem::absolute(data), kToken, {"--workers", "1"});
    expectScansIntact(server, jobs, files, data);
  }
  std::filesystem::create_directory_symlink(data, dir / "link");
  {
    ServerProcess server(dir / "link", kToken, {"--workers", "1"});
    expectScansIntact(server, jobs, files, data);
  }
}

TEST_P(DataFolderTest, ARestoredCopyElsewhereKeepsItsScansAndReadsItsOwnFiles) {
  std::vector<json> jobs;
  std::set<std::string> files;
  {
    ServerProcess server(data, kToken, {"--workers", "1"});
    jobs = uploadTwo(server);
    ASSERT_EQ(jobs.size(), 2U);
    files = namesIn(data / "scans");
  }
  // A row written before paths were relative names the old folder absolutely.
  {
    const auto db = database.connect();
    storage::Statement(*db, "UPDATE scans SET file_path = ? WHERE id = 1")
        .bind(1, (data / "scans" / "1.xyz").string())
        .run();
  }
  const std::filesystem::path restored = dir / "restored" / "var";
  std::filesystem::create_directories(restored.parent_path());
  std::filesystem::copy(data, restored, std::filesystem::copy_options::recursive);
  std::filesystem::remove_all(data);
  ServerProcess server(restored, kToken, {"--workers", "1"});
  expectScansIntact(server, jobs, files, restored);
  // SQLite's records were copied with the folder; PostgreSQL's stayed where they were.
  const std::string sql = "SELECT file_path FROM scans WHERE id = 1";
  const auto paths = sqlite() ? TestDatabase(GetParam(), restored / "towerscan.db").column(sql)
                              : database.column(sql);
  EXPECT_EQ(paths.at(0), "scans/1.xyz") << "the old absolute path is rewritten at start";
}

// SQLite's file has one server; on PostgreSQL the API nodes share the folder.
struct DataFolderSqliteTest : DataFolderTest {};

TEST_P(DataFolderSqliteTest, ASecondServerOnTheFolderRefusesToStartAndTouchesNothing) {
  ServerProcess first(data, kToken, {"--workers", "1", "--timeout-s", "5"});
  // An upload in flight: its .part file must survive the second server's start.
  RawConnection upload(first.port());
  ASSERT_TRUE(
      upload.send("PUT /api/v1/scans?tower=T&segment=S&units=mm HTTP/1.1\r\n"
                  "Host: 127.0.0.1\r\nAuthorization: Bearer " +
                  kToken + "\r\nContent-Length: 100000\r\n\r\n1 2 3\n"));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::filesystem::is_empty(data / "uploads") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto parts = namesIn(data / "uploads");
  ASSERT_EQ(parts.size(), 1U);
  try {
    ServerProcess second(data, kToken, {"--workers", "1"});
    FAIL() << "a second server started on the same data folder";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(data.string()), std::string::npos) << message;
    EXPECT_NE(message.find("pid " + std::to_string(first.pid())), std::string::npos) << message;
  }
  EXPECT_EQ(namesIn(data / "uploads"), parts) << "the in-flight upload was deleted";
  EXPECT_TRUE(first.alive());
}

TEST_P(DataFolderTest, AServerWhosePortIsTakenExitsWithoutRequeueingAnyJob) {
  // A job left running (as by a server that was killed), and a partial upload.
  {
    const storage::SharedDirStore files(data);
    const auto store = database.openStore();
    storage::NewScan scan{"T", "S", 1, "mm", "xyz", std::nullopt, 6, "00", std::nullopt};
    (void)testing::addScan(*store, files, scan, "1 2 3\n");
    ASSERT_TRUE(store->claimNextJob());
  }
  writeFile(data / "uploads" / "left.part", "half");
  const int taken = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(taken, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(taken, 1), 0);
  socklen_t length = sizeof address;
  ::getsockname(taken, reinterpret_cast<sockaddr*>(&address), &length);
  const std::string port = std::to_string(ntohs(address.sin_port));
  EXPECT_THROW(ServerProcess(data, kToken, {"--port", port}), std::runtime_error);
  ::close(taken);
  EXPECT_EQ(database.column("SELECT state FROM jobs WHERE id = 1").at(0), "running");
  EXPECT_TRUE(std::filesystem::exists(data / "uploads" / "left.part"));
}

INSTANTIATE_TEST_SUITE_P(Backends, DataFolderTest, bothBackends(), backendName);
INSTANTIATE_TEST_SUITE_P(Sqlite, DataFolderSqliteTest, ::testing::Values(storage::Backend::Sqlite),
                         backendName);

}  // namespace
}  // namespace towerscan::testing
