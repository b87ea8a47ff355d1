#include "api/Middleware.h"

#include "api/Dashboard.h"
#include "api/Http.h"
#include "api/HttpSupport.h"
#include "api/Metrics.h"
#include "api/Problem.h"
#include "api/RequestChecks.h"
#include "api/Routes.h"
#include "api/Text.h"
#include "api/TusRoutes.h"
#include "storage/Sha256.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <random>
#include <regex>
#include <vector>

namespace towerscan::api {
namespace {

using Clock = std::chrono::steady_clock;

// Per-thread state of the request being served: httplib runs a request start to end on
// one thread, and its hooks (expect, pre-routing, error, logger) get no shared slot.
struct RequestState {
  bool active = false;
  std::string id;
  Clock::time_point start;
  std::uint64_t bytes_in = 0;
};
thread_local RequestState t_request;

std::string randomId() {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(rng()));
  return text;
}

void beginRequest(httplib::Response& res) {
  if (!t_request.active) {
    t_request = {true, randomId(), Clock::now(), 0};
  }
  if (!res.has_header("X-Request-Id")) res.set_header("X-Request-Id", t_request.id);
}

// Reads and discards the rest of a body, so that a refused request leaves the
// keep-alive connection at the start of the next request.
// A chunked body announces no length: it is read up to the same bound, and the reader's
// false then ends the connection.
// Returns false when the rest was not read: the connection must then close.
bool drainBody(const httplib::Request& req, const httplib::ContentReader& reader) {
  if (req.get_header_value<std::uint64_t>("Content-Length") > kMaxDrainBytes) return false;
  std::uint64_t seen = 0;
  const auto discard = [&seen](const char*, std::size_t size) {
    seen += size;
    return seen <= kMaxDrainBytes;
  };
  if (req.is_multipart_form_data()) {
    return reader([](const httplib::MultipartFormData&) { return true; }, discard);
  }
  return reader(discard);
}

// The one place a failure becomes a problem document.
void answerFailure(httplib::Response& res, const std::exception& error, ApiContext& ctx) {
  const Problem problem = problemFrom(error);
  const std::string line = "request " + t_request.id + ": " + error.what();
  // Busy (503) and a full disk (507) are the site's conditions, not server faults.
  if (problem.status == 503 || problem.status == 507) {
    if (ctx.log_warning) ctx.log_warning(line);
  } else if (problem.status >= 500 && ctx.log_error) {
    ctx.log_error(line);
  }
  // A cut-off upload's rest is not read: the connection ends with the answer.
  sendProblem(res, problem);
  if (problem.status == 408) closeAfterAnswer(res);
}

const httplib::ContentReader& noBody() {
  static const httplib::ContentReader reader(
      [](const httplib::ContentReceiver&) { return true; },
      [](const httplib::MultipartContentHeader&, const httplib::ContentReceiver&) { return true; });
  return reader;
}

bool isPublic(const std::string& path) {
  return path == "/healthz" || path == "/readyz" || dashboardAsset(path) != nullptr;
}

// Empty when the request may pass; otherwise the 401 detail.
std::string authProblem(const httplib::Request& req, const ApiContext& ctx) {
  if (ctx.options.token.empty() || isPublic(req.path)) return {};
  // Whole: httplib's get_header_value would end "Bearer secret\0garbage" at the NUL.
  const std::string header = wholeHeader(req, "Authorization");
  constexpr std::string_view scheme = "bearer ";
  if (header.empty()) return "an Authorization: Bearer token is required";
  // The scheme is case-insensitive (RFC 9110 11.1).
  const auto same = [](char expected, char got) {
    return std::tolower(static_cast<unsigned char>(got)) == static_cast<unsigned char>(expected);
  };
  if (header.size() <= scheme.size() ||
      !std::equal(scheme.begin(), scheme.end(), header.begin(), same)) {
    return "the Authorization header must be \"Bearer <token>\"";
  }
  if (!tokenMatches(std::string_view(header).substr(scheme.size()), ctx.options.token)) {
    return "the token is not valid";
  }
  return {};
}

// Empty when the body's framing is sound. httplib reads Content-Length "1e3" as 1 and
// takes the first of two differing lengths; either would leave bytes of the body to be
// read as another request.
std::string framingProblem(const httplib::Request& req) {
  if (req.get_header_value_count("Authorization") > 1) {
    return "the request has more than one Authorization header";
  }
  const std::size_t lengths = req.get_header_value_count("Content-Length");
  if (lengths == 0) return {};
  if (req.has_header("Transfer-Encoding")) {
    return "a request must not have both Content-Length and Transfer-Encoding";
  }
  const std::string first = req.get_header_value("Content-Length");
  for (std::size_t i = 0; i < lengths; ++i) {
    const std::string value = req.get_header_value("Content-Length", i);
    if (value != first) return "the request has differing Content-Length headers";
    if (value.empty() || value.find_first_not_of("0123456789") != std::string::npos) {
      return "Content-Length must be a decimal number of bytes";
    }
  }
  return {};
}

void answerUnauthorized(httplib::Response& res, const std::string& detail) {
  res.set_header("WWW-Authenticate", "Bearer");
  sendProblem(res, makeProblem(401, detail));
}

struct CompiledRoute {
  Route route;
  std::regex pattern;
};

const std::vector<CompiledRoute>& compiledRoutes() {
  static const std::vector<CompiledRoute> table = [] {
    std::vector<CompiledRoute> out;
    for (const Route& route : routes())
      out.push_back({route, std::regex(routePattern(route.path))});
    return out;
  }();
  return table;
}

// The methods that serve this path ("" for none), for 404, 405 and Allow; HEAD wherever GET.
std::string allowedMethods(const std::string& path) {
  std::string allow;
  for (const auto& [route, pattern] : compiledRoutes()) {
    if (std::regex_match(path, pattern)) {
      if (!allow.empty()) allow += ", ";
      allow += methodName(route.method);
      if (route.method == Method::Get) allow += ", HEAD";
    }
  }
  return allow;
}

// httplib serves HEAD by the GET handler and sends no body.
bool hasRoute(const std::string& method, const std::string& path) {
  const std::string& as = method == "HEAD" ? std::string("GET") : method;
  for (const auto& [route, pattern] : compiledRoutes()) {
    if (methodName(route.method) == as && std::regex_match(path, pattern)) return true;
  }
  return false;
}

// A query parameter the route does not take would be ignored silently (`jobs?scan=1` listing
// every job): refused, as is one given twice.
void checkQuery(const httplib::Request& req, const Route& route) {
  const std::vector<std::string_view> names = queryNames(route);
  for (auto it = req.params.begin(); it != req.params.end();
       it = req.params.upper_bound(it->first)) {
    const std::string& key = it->first;
    if (std::find(names.begin(), names.end(), key) == names.end()) {
      fail(400,
           "unknown query parameter \"" + key + "\"; " +
               (names.empty() ? std::string("this route takes none")
                              : "this route takes " + std::string(route.query)),
           "unknown-parameter");
    }
    if (req.params.count(key) > 1) {
      fail(400, "query parameter \"" + key + "\" is given more than once", "unknown-parameter");
    }
  }
}

}  // namespace

void countBytesIn(std::uint64_t bytes) {
  t_request.bytes_in = bytes;
}

httplib::Server::Handler withoutBody(Handler handler, const Route& route, ApiContext& ctx) {
  return [handler, route, &ctx](const httplib::Request& req, httplib::Response& res) {
    try {
      checkQuery(req, route);
      handler(req, res, noBody(), ctx);
    } catch (const std::exception& e) {
      answerFailure(res, e, ctx);
    }
  };
}

httplib::Server::HandlerWithContentReader withBody(Handler handler, const Route& route,
                                                   ApiContext& ctx) {
  return [handler, route, &ctx](const httplib::Request& req, httplib::Response& res,
                                const httplib::ContentReader& reader) {
    bool consumed = false;
    bool read_all = false;  // the body was read to its end
    const httplib::ContentReader tracked(
        [&](httplib::ContentReceiver receiver) {
          consumed = true;
          read_all = reader(std::move(receiver));
          return read_all;
        },
        [&](httplib::MultipartContentHeader header, httplib::ContentReceiver receiver) {
          consumed = true;
          read_all = reader(std::move(header), std::move(receiver));
          return read_all;
        });
    try {
      // Requests with a body are authenticated here rather than before routing, so that a
      // refusal can still drain the body.
      if (const std::string detail = authProblem(req, ctx); !detail.empty()) {
        res.set_header("WWW-Authenticate", "Bearer");
        throw ApiError(401, detail);
      }
      checkQuery(req, route);
      handler(req, res, tracked, ctx);
    } catch (const std::exception& e) {
      const bool drained = consumed ? read_all : drainBody(req, reader);
      answerFailure(res, e, ctx);
      // The unread rest of the body must not be read as the next request.
      if (!drained) closeAfterAnswer(res);
    }
  };
}

bool tokenMatches(std::string_view presented, std::string_view expected) {
  // Compare digests, so neither the length nor the first differing byte shows in timing.
  storage::Sha256 a;
  a.update(presented);
  storage::Sha256 b;
  b.update(expected);
  const std::string x = a.hexDigest();
  const std::string y = b.hexDigest();
  unsigned char diff = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    diff = static_cast<unsigned char>(diff | (x[i] ^ y[i]));
  }
  return diff == 0;
}

void installMiddleware(httplib::Server& server, ApiContext& ctx, Handler bodyless_retry) {
  server.set_payload_max_length(static_cast<std::size_t>(ctx.options.max_upload_bytes));

  server.set_pre_routing_handler([&ctx, bodyless_retry](const httplib::Request& req,
                                                        httplib::Response& res) {
    beginRequest(res);
    // httplib bounds each header line (8 KiB) but not their number.
    constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
    std::size_t header_bytes = 0;
    for (const auto& [name, value] : req.headers) header_bytes += name.size() + value.size() + 4;
    if (header_bytes > kMaxHeaderBytes) {
      sendProblem(res,
                  makeProblem(431, "the request headers are " + std::to_string(header_bytes) +
                                       " bytes; the limit is " + std::to_string(kMaxHeaderBytes)));
      closeAfterAnswer(res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (const std::string problem = transferCodingProblem(req); !problem.empty()) {
      sendProblem(res, makeProblem(501, problem));
      closeAfterAnswer(res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (const std::string problem = framingProblem(req); !problem.empty()) {
      sendProblem(res, makeProblem(400, problem));
      closeAfterAnswer(res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (ctx.options.token.empty()) {
      std::string problem = loopbackHostProblem(req, ctx.options.port);
      if (problem.empty()) problem = crossOriginProblem(req);
      if (!problem.empty()) {
        // The refused body is not read: the connection ends with this answer.
        sendProblem(res, makeProblem(403, problem));
        closeAfterAnswer(res);
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    const bool has_body = req.has_header("Transfer-Encoding") ||
                          req.get_header_value<std::uint64_t>("Content-Length") > 0;
    // A request with a body is authenticated by its handler, which can drain the body.
    const bool body_route = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    if (!(has_body && body_route && hasRoute(req.method, req.path))) {
      if (const std::string detail = authProblem(req, ctx); !detail.empty()) {
        answerUnauthorized(res, detail);
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    // Unknown paths and methods are answered before httplib would read a body.
    if (!hasRoute(req.method, req.path)) {
      const std::string allow = allowedMethods(req.path);
      if (allow.empty()) {
        sendProblem(res, makeProblem(404, "no such resource: " + req.path));
      } else {
        res.set_header("Allow", allow);
        sendProblem(res, makeProblem(405, req.method + " is not allowed on " + req.path +
                                              "; allowed: " + allow));
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    // httplib reads a POST without Content-Length until the connection closes: refuse it,
    // except for the body-less retry, which is answered here.
    const bool has_body_framing =
        req.has_header("Content-Length") || req.has_header("Transfer-Encoding");
    if (body_route && !has_body_framing) {
      static const std::regex retry(routePattern("/api/v1/jobs/{id}/retry"));
      std::smatch match;
      if (std::regex_match(req.path, match, retry)) {
        httplib::Request copy = req;
        copy.matches = match;
        try {
          checkQuery(req, Route{Method::Post, "/api/v1/jobs/{id}/retry"});
          bodyless_retry(copy, res, noBody(), ctx);
        } catch (const std::exception& e) {
          answerFailure(res, e, ctx);
        }
      } else {
        sendProblem(res, makeProblem(411,
                                     "a Content-Length header (or chunked encoding) is "
                                     "required"));
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  // Every answer under /api/v1/uploads, the middleware's refusals included, names tus 1.0.
  server.set_post_routing_handler(addTusHeaders);

  server.set_exception_handler(
      [&ctx](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        beginRequest(res);
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          answerFailure(res, e, ctx);
        } catch (...) {
          sendProblem(res, makeProblem(500, "internal error; see the server log"));
        }
      });

  server.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
        beginRequest(res);
        if (res.get_header_value("Content-Type") == kProblemContentType) {
          return httplib::Server::HandlerResponse::Unhandled;
        }
        std::string detail;
        Problem problem;
        if (res.status == 404) {
          problem = makeProblem(404, "no such resource: " + req.path);
        } else if (res.status == 413) {
          problem = makeProblem(413, "the body is larger than the limit");
        } else if (res.status == 400) {
          // What follows a request httplib could not parse cannot be trusted as a request.
          problem = makeProblem(400, "malformed request (request line, headers or body)");
        } else {
          problem = makeProblem(res.status, "the request could not be served");
        }
        sendProblem(res, problem);
        // What follows a request httplib could not parse cannot be trusted as a request.
        if (res.status == 400 || res.status == 414) closeAfterAnswer(res);
        return httplib::Server::HandlerResponse::Handled;
      }));

  server.set_logger([&ctx](const httplib::Request& req, const httplib::Response& res) {
    if (ctx.metrics) {
      const auto seconds = t_request.active
                               ? std::chrono::duration<double>(Clock::now() - t_request.start)
                               : std::chrono::duration<double>::zero();
      ctx.metrics->countRequest(req.method, req.path, res.status, seconds.count());
      ctx.metrics->countUploadBytes(t_request.bytes_in);
    }
    if (ctx.log_request) {
      RequestLog entry;
      entry.id = res.get_header_value("X-Request-Id");
      entry.method = req.method;
      entry.path = req.path;
      entry.status = res.status;
      entry.bytes_in = t_request.bytes_in;
      // A closing answer (closeAfterAnswer) has its body in a provider.
      entry.bytes_out = res.body.empty() ? res.content_length_ : res.body.size();
      entry.ms =
          t_request.active
              ? std::chrono::duration<double, std::milli>(Clock::now() - t_request.start).count()
              : 0.0;
      entry.remote = req.remote_addr;
      ctx.log_request(entry);
    }
    t_request.active = false;
  });
}

std::string readJsonBody(const httplib::Request& req, const httplib::ContentReader& reader,
                         const ApiContext& ctx) {
  // A browser sends text/plain across sites without asking (a CORS "simple" request).
  if (!isJsonMediaType(req.get_header_value("Content-Type"))) {
    fail(415, "the body must be sent as Content-Type: application/json");
  }
  std::string text;
  bool too_large = false;
  std::uint64_t seen = 0;
  const bool ok = reader([&](const char* data, std::size_t size) {
    seen += size;
    if (too_large || text.size() + size > ctx.options.max_json_bytes) {
      // Read on for a while, so a client still sending gets to read the 413.
      too_large = true;
      text.clear();
      return seen <= kMaxDrainBytes;
    }
    text.append(data, size);
    return true;
  });
  if (too_large) {
    fail(413, "the JSON body exceeds " + std::to_string(ctx.options.max_json_bytes) + " bytes");
  }
  if (!ok) fail(400, "the body was interrupted");
  return text;
}

}  // namespace towerscan::api
