#pragma once
/// The one place that turns failures into RFC 9457 application/problem+json.

#include <nlohmann/json.hpp>

#include <exception>
#include <string>

namespace towerscan::api {

struct Problem {
  int status = 500;
  std::string title;
  std::string detail;
  std::string type = "about:blank";
  /// The URI of the resource the problem concerns (e.g. a check stored as failed); may be empty.
  std::string instance;

  [[nodiscard]] nlohmann::json toJson() const;
};

/// A problem with the standard reason phrase of `status` as its title.
[[nodiscard]] Problem makeProblem(int status, std::string detail);

/// Maps any exception to a problem: engine::Error by its kind, ApiError by its
/// status, a full disk (SQLITE_FULL, ENOSPC) to 507, anything else to a 500 whose detail
/// names no internals.
[[nodiscard]] Problem problemFrom(const std::exception& error);

/// Thrown by handlers to answer with a given status and detail.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& detail) : std::runtime_error(detail), status_(status) {}
  [[nodiscard]] int status() const { return status_; }

 private:
  int status_;
};

inline constexpr const char* kProblemContentType = "application/problem+json";

}  // namespace towerscan::api
