#pragma once
/// POST and PUT /api/v1/scans: streams the scan file(s) to disk within the size, rate and
/// concurrency limits, checks their format, stores the scan and queues its analysis.
/// A repeated Idempotency-Key replays the first answer (api/UploadReplay.h).

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

void receiveUpload(const httplib::Request& req, httplib::Response& res,
                   const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
