#pragma once
/// The assembly-check routes: POST /api/v1/assembly-checks and GET /api/v1/assembly-checks/{id}.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// Creates a check of two scans and computes it at once when both are analysed: 201 with
/// the report, 202 while waiting, 422 when it fails or the pair is not valid.
void createCheck(const httplib::Request& req, httplib::Response& res,
                 const httplib::ContentReader& body, ApiContext& ctx);

/// The check's document (with an ETag); 404 for no check.
void getCheck(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& body, ApiContext& ctx);

/// One page of checks, by id, filtered by tower, segment or scan (either side), state,
/// current and within_tolerance.
void listChecks(const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
