#pragma once
/// Everything around the handlers: request ids, header and framing limits, the loopback
/// and token checks, 404/405/411 before a body is read, the one mapping of failures to
/// problem documents, draining refused bodies, and the request log and metrics.

#include "api/ApiContext.h"
#include "api/Routes.h"

#include <httplib.h>

#include <cstdint>

namespace towerscan::api {

/// Not worth reading more of a refused body: the leftover bytes then fail to parse as a
/// request and httplib ends the connection.
inline constexpr std::uint64_t kMaxDrainBytes = std::uint64_t{64} << 20;

/// Records the body bytes the current request received, for its log line and metrics.
void countBytesIn(std::uint64_t bytes);

/// `handler` as a GET (and HEAD) or DELETE handler of `route` (its body reader reads nothing);
/// a query parameter the route does not take, or one given twice, is a 400; failures become
/// problem documents.
[[nodiscard]] httplib::Server::Handler withoutBody(Handler handler, const Route& route,
                                                   ApiContext& ctx);

/// `handler` as a POST or PUT handler of `route`: authenticated here, so that a refusal can
/// still drain the body; query parameters as withoutBody; failures become problem documents.
[[nodiscard]] httplib::Server::HandlerWithContentReader withBody(Handler handler,
                                                                 const Route& route,
                                                                 ApiContext& ctx);

/// A JSON request's body text within max_json_bytes (413 beyond, 415 for another media type);
/// api/RequestBodies parses it.
[[nodiscard]] std::string readJsonBody(const httplib::Request& req,
                                       const httplib::ContentReader& reader, const ApiContext& ctx);

/// Installs the pre-routing, exception, error and logging hooks. `bodyless_retry` serves
/// POST /api/v1/jobs/{id}/retry sent without body framing, which other POSTs are refused for.
void installMiddleware(httplib::Server& server, ApiContext& ctx, Handler bodyless_retry);

}  // namespace towerscan::api
