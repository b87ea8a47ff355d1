#pragma once
/// The one place that turns failures into RFC 9457 application/problem+json.

#include <nlohmann/json.hpp>

#include <exception>
#include <string>
#include <string_view>

namespace towerscan::api {

/// The problem types (docs/API.md, "Errors"): `urn:towerscan:problem:<slug>`. Each status
/// has its own; the causes scripts branch on have theirs.
[[nodiscard]] std::string problemType(std::string_view slug);
/// The slug of a status's own type ("not-found" for 404).
[[nodiscard]] std::string_view statusSlug(int status);

struct Problem {
  int status = 500;
  std::string title;
  std::string detail;
  std::string type;
  /// The URI of the resource the problem concerns (e.g. a check stored as failed); may be empty.
  std::string instance;

  [[nodiscard]] nlohmann::json toJson() const;
};

/// A problem with the standard reason phrase of `status` as its title, of type `slug`
/// (the status's own when empty).
[[nodiscard]] Problem makeProblem(int status, std::string detail, std::string_view slug = {});

/// Maps any exception to a problem: engine::Error by its kind, ApiError by its
/// status, a full disk (SQLITE_FULL, ENOSPC) to 507, anything else to a 500 whose detail
/// names no internals.
[[nodiscard]] Problem problemFrom(const std::exception& error);

/// Thrown by handlers to answer with a given status, detail and problem type slug.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& detail, std::string_view slug = {})
      : std::runtime_error(detail), status_(status), slug_(slug) {}
  [[nodiscard]] int status() const { return status_; }
  [[nodiscard]] const std::string& slug() const { return slug_; }

 private:
  int status_;
  std::string slug_;
};

inline constexpr const char* kProblemContentType = "application/problem+json";

}  // namespace towerscan::api
