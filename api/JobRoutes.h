#pragma once
/// The job routes: /api/v1/jobs, /api/v1/jobs/{id} and its retry.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// A page of jobs, optionally of one state, with a next link.
void listJobs(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& body, ApiContext& ctx);

/// One job; 404 for no job.
void getJob(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& body,
            ApiContext& ctx);

/// Cancels a queued job (200) or asks a running one to stop (202); 409 when finished.
void cancelJob(const httplib::Request& req, httplib::Response& res,
               const httplib::ContentReader& body, ApiContext& ctx);

/// Queues a failed or cancelled job again (202); any body is ignored.
void retryJob(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
