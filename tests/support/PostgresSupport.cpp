#include "tests/support/PostgresSupport.h"

#include "storage/Database.h"
#include "storage/PostgresDatabase.h"
#include "tests/support/TestSupport.h"

#include <unistd.h>
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace towerscan::testing {
namespace {

std::string script() {
  return (sourceDir() / "tests" / "support" / "postgres.sh").string();
}

// The server this process started because no fixture's server was named; stopped at exit.
class OwnServer {
 public:
  OwnServer()
      : url_file_(std::filesystem::temp_directory_path() /
                  ("towerscan-pg-" + std::to_string(::getpid()) + ".url")) {
    const std::string command = "bash " + script() + " start " + url_file_.string() + " >/dev/null";
    if (std::system(command.c_str()) != 0) {
      throw std::runtime_error("cannot start the test PostgreSQL (tests/support/postgres.sh)");
    }
  }
  ~OwnServer() {
    const std::string command = "bash " + script() + " stop " + url_file_.string();
    if (std::system(command.c_str()) != 0) {
      // Nothing more to do at exit; the folder is in /tmp.
    }
  }
  OwnServer(const OwnServer&) = delete;
  OwnServer& operator=(const OwnServer&) = delete;
  [[nodiscard]] const std::filesystem::path& urlFile() const { return url_file_; }

 private:
  std::filesystem::path url_file_;
};

std::string readUrl(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string url;
  if (!(in >> url)) throw std::runtime_error("no PostgreSQL URL in " + file.string());
  return url;
}

// The admin database's URL (…/postgres) of the run's server.
const std::string& adminUrl() {
  static const std::string url = [] {
    if (const char* file = std::getenv("TOWERSCAN_TEST_POSTGRES");
        file && std::filesystem::exists(file)) {
      return readUrl(file);
    }
    static const OwnServer server;
    return readUrl(server.urlFile());
  }();
  return url;
}

}  // namespace

std::string backendName(const ::testing::TestParamInfo<storage::Backend>& info) {
  return info.param == storage::Backend::Postgres ? "Postgres" : "Sqlite";
}

TestDatabase::TestDatabase(storage::Backend backend, std::filesystem::path sqlite_path)
    : backend_(backend), sqlite_path_(std::move(sqlite_path)) {
  if (backend_ != storage::Backend::Postgres) return;
  static std::atomic<int> counter{0};
  name_ = "towerscan_test_" + std::to_string(::getpid()) + "_" + std::to_string(++counter);
  const std::string& admin = adminUrl();
  storage::PostgresDatabase(admin).exec("CREATE DATABASE " + name_ +
                                        " TEMPLATE template0 STRATEGY FILE_COPY");
  url_ = admin.substr(0, admin.rfind('/') + 1) + name_;
}

TestDatabase::~TestDatabase() {
  if (name_.empty()) return;
  try {
    storage::PostgresDatabase(adminUrl())
        .exec("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
  } catch (const storage::DbError&) {
    // The server stops with the run and takes the database with it.
  }
}

std::unique_ptr<storage::Connection> TestDatabase::connect() const {
  if (backend_ == storage::Backend::Postgres) {
    return std::make_unique<storage::PostgresDatabase>(url_);
  }
  return std::make_unique<storage::Database>(sqlite_path_.string());
}

std::vector<std::string> TestDatabase::column(const std::string& sql) const {
  const auto db = connect();
  storage::Statement s(*db, sql);
  std::vector<std::string> values;
  while (s.step()) values.push_back(s.text(0));
  return values;
}

std::int64_t TestDatabase::rows(const std::string& table) const {
  return std::stoll(column("SELECT COUNT(*) FROM " + table).at(0));
}

std::unique_ptr<storage::Store> TestDatabase::openStore() const {
  return storage::openStore(url_, sqlite_path_);
}

}  // namespace towerscan::testing
