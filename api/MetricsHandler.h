#pragma once
/// GET /metrics: the registry's counters plus the job gauges read from the store.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// Answers 200 with the exposition text; 404 when the server collects no metrics.
void serveMetrics(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
