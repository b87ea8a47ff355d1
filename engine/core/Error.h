#pragma once
/// The engine's one error policy.
///
/// - Invalid input (a file that cannot be read, a scan without an end face, a
///   face without four sides) throws `engine::Error` naming the stage.
/// - Poor but usable input adds a line to the stage result's `warnings`.
/// - A stage never returns a made-up result instead of throwing.
/// `api/` maps `Error` to application/problem+json in one place.

#include <stdexcept>
#include <string>

namespace towerscan::engine {

/// What kind of failure, so callers (HTTP, CLI) can pick a status or exit code.
enum class ErrorKind {
  InvalidInput,  ///< the input is malformed or cannot be what it claims
  NotFound,      ///< a file or feature that must exist is missing
  Unsupported,   ///< a valid input we do not handle (e.g. LAZ)
  Cancelled,     ///< the caller asked to stop at a stage boundary
  Internal,      ///< a bug or resource failure on our side
};

class Error : public std::runtime_error {
 public:
  Error(std::string stage, const std::string& message, ErrorKind kind = ErrorKind::InvalidInput)
      : std::runtime_error(stage + ": " + message), stage_(std::move(stage)), kind_(kind),
        message_(message) {}

  /// The stage that failed, e.g. "io.ply", "faces", "corners".
  [[nodiscard]] const std::string& stage() const { return stage_; }
  [[nodiscard]] ErrorKind kind() const { return kind_; }
  /// The message without the stage prefix.
  [[nodiscard]] const std::string& message() const { return message_; }

 private:
  std::string stage_;
  ErrorKind kind_;
  std::string message_;
};

}  // namespace towerscan::engine
