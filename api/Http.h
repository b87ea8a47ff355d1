#pragma once
/// The REST API on a cpp-httplib server: routes, authentication, request ids, request
/// logging and the one mapping of every failure to application/problem+json.

#include "api/ApiContext.h"

#include <httplib.h>

#include <string_view>

namespace towerscan::api {

/// Registers every route of routes() and the middleware on `server`. Throws
/// std::logic_error when a route has no handler (a programming error caught by tests).
void mountApi(httplib::Server& server, ApiContext& context);

/// Constant-time equality of a presented token and the configured one.
[[nodiscard]] bool tokenMatches(std::string_view presented, std::string_view expected);

}  // namespace towerscan::api
