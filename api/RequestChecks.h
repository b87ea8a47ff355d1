#pragma once
/// Checks of a request's headers made before routing: the Host and Origin a server
/// without a token accepts, the transfer codings it reads, and header values read whole
/// (httplib's get_header_value ends at a NUL).

#include <httplib.h>

#include <string>

namespace towerscan::api {

/// The first `name` header's whole value, NULs included; empty when there is none.
[[nodiscard]] std::string wholeHeader(const httplib::Request& req, const char* name);

/// Without a token the server trusts its loopback clients, so it must not serve a page of
/// another site that reached it by DNS rebinding: empty when Host is absent (not a
/// browser) or a loopback IP literal (127.0.0.0/8, [::1]) or localhost, with `port` when
/// it names one; else the 403 detail.
[[nodiscard]] std::string loopbackHostProblem(const httplib::Request& req, int port);

/// Without a token, a write (POST, PUT, DELETE) a browser sends on behalf of another
/// site's page: Sec-Fetch-Site other than same-origin or none, or an Origin other than
/// http://<Host>. Empty when the request may pass (clients that send neither header, and
/// the dashboard's own same-origin requests); else the 403 detail.
[[nodiscard]] std::string crossOriginProblem(const httplib::Request& req);

/// Empty unless Transfer-Encoding names something other than one "chunked": httplib would
/// read such a body to the end of the connection and the client would never get an
/// answer. Else the 501 detail.
[[nodiscard]] std::string transferCodingProblem(const httplib::Request& req);

/// Sends `res` as it is and then ends the connection. httplib keeps a connection open
/// after any answer, even one saying Connection: close, and would read what follows a
/// refused request (an unread body, garbage) as further requests; a body provider that
/// reports failure after writing the whole body is the one way it closes after answering.
void closeAfterAnswer(httplib::Response& res);

/// True for "application/json", any case, with or without parameters (charset).
[[nodiscard]] bool isJsonMediaType(const std::string& content_type);

}  // namespace towerscan::api
