#include "api/RequestChecks.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <memory>
#include <string_view>

namespace towerscan::api {
namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

bool isWrite(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "DELETE" || method == "PATCH";
}

}  // namespace

std::string wholeHeader(const httplib::Request& req, const char* name) {
  const auto it = req.headers.find(name);
  return it == req.headers.end() ? std::string() : it->second;
}

std::string loopbackHostProblem(const httplib::Request& req, int port) {
  if (!req.has_header("Host")) return {};
  const std::string host = lower(trim(wholeHeader(req, "Host")));
  // The name, and the port after it: "[::1]:8080", "127.0.0.1:8080", "localhost".
  const std::size_t colon = host.rfind(':');
  const bool has_port = colon != std::string::npos && host.find(']', colon) == std::string::npos;
  const std::string name = has_port ? host.substr(0, colon) : host;
  const bool port_ok = !has_port || port <= 0 || host.substr(colon + 1) == std::to_string(port);
  // An IP literal or localhost: no DNS name an attacker controls (rebinding) can be one.
  in_addr v4{};
  const bool loopback_v4 =
      ::inet_pton(AF_INET, name.c_str(), &v4) == 1 && (ntohl(v4.s_addr) >> 24) == 127;
  if (port_ok && (name == "localhost" || name == "[::1]" || loopback_v4)) return {};
  std::string problem =
      "without a token this server answers only Host 127.0.0.1 (or another 127.x address), "
      "localhost or [::1]";
  if (port > 0) problem += " with port " + std::to_string(port);
  problem += "; set a token to serve other names";
  return problem;
}

std::string crossOriginProblem(const httplib::Request& req) {
  if (!isWrite(req.method)) return {};
  if (req.has_header("Sec-Fetch-Site")) {
    const std::string site = lower(trim(wholeHeader(req, "Sec-Fetch-Site")));
    if (site != "same-origin" && site != "none") {
      return "a " + req.method + " from another site's page (Sec-Fetch-Site: " + site +
             ") is refused without a token";
    }
  }
  if (req.has_header("Origin")) {
    const std::string origin = lower(trim(wholeHeader(req, "Origin")));
    const std::string own = "http://" + lower(trim(wholeHeader(req, "Host")));
    if (origin != own) {
      return "a " + req.method + " from origin " + origin + " is refused without a token (only " +
             own + ")";
    }
  }
  return {};
}

std::string transferCodingProblem(const httplib::Request& req) {
  const std::size_t count = req.get_header_value_count("Transfer-Encoding");
  if (count == 0) return {};
  const std::string coding = lower(trim(wholeHeader(req, "Transfer-Encoding")));
  if (count == 1 && coding == "chunked") return {};
  return "Transfer-Encoding \"" + coding +
         "\" is not supported: send the body as is (Content-Length) or chunked";
}

void closeAfterAnswer(httplib::Response& res) {
  res.set_header("Connection", "close");
  if (res.body.empty()) return;
  auto body = std::make_shared<std::string>(std::move(res.body));
  res.body.clear();
  const std::string type = res.get_header_value("Content-Type");
  res.headers.erase("Content-Type");
  res.set_content_provider(body->size(), type,
                           [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             sink.write(body->data() + offset, length);
                             return false;
                           });
}

bool isJsonMediaType(const std::string& content_type) {
  const std::string_view view = content_type;
  return lower(trim(view.substr(0, view.find(';')))) == "application/json";
}

}  // namespace towerscan::api
