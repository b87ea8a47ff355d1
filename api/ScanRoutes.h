#pragma once
/// The scan routes but the upload (api/UploadReceiver.h): GET and DELETE
/// /api/v1/scans/{id}, its analysis and its end faces' contours.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// One page of scans, by id, filtered by tower, segment, state (of the latest job) and current
/// (newest of its segment).
void listScans(const httplib::Request& req, httplib::Response& res,
               const httplib::ContentReader& body, ApiContext& ctx);

/// The scan's summary and whether it is analysed; 404 for no scan.
void getScan(const httplib::Request& req, httplib::Response& res,
             const httplib::ContentReader& body, ApiContext& ctx);

/// Deletes the scan with its jobs, analysis, checks and files: 200 with what went, 404 for no
/// scan, 409 while one of its jobs runs (naming the job to cancel first). A file that
/// cannot be removed is logged (the start-up sweep retries it).
void deleteScan(const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader& body, ApiContext& ctx);

/// The stored analysis; 404 for no scan, 409 while not analysed.
void getAnalysis(const httplib::Request& req, httplib::Response& res,
                 const httplib::ContentReader& body, ApiContext& ctx);

/// One end face's contour; 404 for no scan or no such face, 409 while not analysed.
void getContour(const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
