#pragma once
/// The service's route table: the server registers exactly these, and a test checks
/// that openapi.yaml documents exactly these.

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::api {

enum class Method { Get, Post, Put, Patch, Delete, Options };

[[nodiscard]] std::string_view methodName(Method method);

struct Route {
  Method method;
  /// OpenAPI path template, e.g. "/api/v1/jobs/{id}".
  std::string_view path;
  /// The query parameters it takes, comma-separated; any other is a 400.
  std::string_view query = {};
};

/// The names in `route.query`.
[[nodiscard]] std::vector<std::string_view> queryNames(const Route& route);

[[nodiscard]] std::span<const Route> routes();

/// The regular expression httplib matches for a path template: {id} takes one path segment
/// (the handler answers 400 when it is not a positive integer), {face} takes upper|lower,
/// {tower} anything (names may hold slashes once decoded; handlers read the raw segment from
/// the target).
[[nodiscard]] std::string routePattern(std::string_view path);

}  // namespace towerscan::api
