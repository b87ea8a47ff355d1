#include "api/ScanRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace towerscan::api {

void deleteScan(const httplib::Request& req, httplib::Response& res, storage::Store& store,
                const storage::DataDir& data, const std::function<void(const std::string&)>& log) {
  const storage::Id id = idParam(req);
  const storage::ScanDeletion deletion = store.deleteScan(id);
  switch (deletion.outcome) {
    case storage::ScanDeletion::Outcome::NotFound:
      fail(404, "scan " + std::to_string(id) + " does not exist");
    case storage::ScanDeletion::Outcome::JobRunning:
      fail(409, "scan " + std::to_string(id) + " has job " + std::to_string(deletion.running_job) +
                    " running: cancel it first (DELETE " + jobLink(deletion.running_job) +
                    "), then delete the scan");
    case storage::ScanDeletion::Outcome::Done:
      break;
  }
  std::int64_t removed = 0;
  for (const std::string& file : deletion.files) {
    std::error_code error;
    if (std::filesystem::remove(data.resolve(file), error)) {
      ++removed;
    } else if (error && log) {
      log("scan " + std::to_string(id) + ": cannot remove a file: " + error.message());
    }
  }
  sendJson(res, 200,
           {{"deleted_scan", id},
            {"jobs", deletion.jobs},
            {"assembly_checks", deletion.checks},
            {"files", removed}});
}

}  // namespace towerscan::api
