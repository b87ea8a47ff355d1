#pragma once
/// The signed-report route: GET /api/v1/assembly-checks/{id}/report.pdf (api/pdf/ReportPdf.h
/// draws it), and the scan files a report names, which the erection's report.pdf
/// (api/ErectionRoutes.h) lists too.

#include "api/pdf/ReportPdf.h"
#include "storage/Store.h"

#include <vector>

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace towerscan::api {

/// The files of scan `scan_id` as a report names them (each station file of a multi-station
/// scan), each with its SHA-256; `role` starts each file's role ("segment N (S13)").
[[nodiscard]] std::vector<ReportFile> scanFiles(storage::Store& store, storage::Id scan_id,
                                                const std::string& role);

/// The check's signed report; 404 for no check, 409 problem+json while it is pending or failed
/// (as plot.svg), 400 for a `project` query parameter that is no name.
void checkReport(const httplib::Request& req, httplib::Response& res, storage::Store& store);

}  // namespace towerscan::api
