#pragma once
/// The webhook outbox as the API shows it: GET /api/v1/webhook-deliveries.

#include "api/ApiContext.h"

#include <httplib.h>

namespace towerscan::api {

/// A page of webhook deliveries, oldest first, optionally of one state, with a next link.
void listWebhookDeliveries(const httplib::Request& req, httplib::Response& res,
                           const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
