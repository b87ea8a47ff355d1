#pragma once
/// Managing stored scans: DELETE /api/v1/scans/{id}.

#include "storage/ScanFiles.h"
#include "storage/Store.h"

#include <functional>
#include <string>

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace towerscan::api {

/// Deletes the scan with its jobs, analysis, checks and files: 200 with what went, 404 for no
/// scan, 409 while one of its jobs runs (naming the job to cancel first). `log` hears of a
/// file that could not be removed (the start-up sweep retries it); it may be empty.
void deleteScan(const httplib::Request& req, httplib::Response& res, storage::Store& store,
                const storage::DataDir& data, const std::function<void(const std::string&)>& log);

}  // namespace towerscan::api
