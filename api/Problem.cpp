#include "api/Problem.h"

#include "engine/core/Error.h"

namespace towerscan::api {
namespace {

std::string reasonPhrase(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 409: return "Conflict";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 422: return "Unprocessable Content";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    case 507: return "Insufficient Storage";
    default: return "Error";
  }
}

int statusFor(engine::ErrorKind kind) {
  switch (kind) {
    case engine::ErrorKind::InvalidInput: return 422;
    case engine::ErrorKind::NotFound: return 404;
    case engine::ErrorKind::Unsupported: return 415;
    case engine::ErrorKind::Cancelled: return 409;
    case engine::ErrorKind::Internal: return 500;
  }
  return 500;
}

}  // namespace

nlohmann::json Problem::toJson() const {
  return {{"type", type}, {"title", title}, {"status", status}, {"detail", detail}};
}

Problem makeProblem(int status, std::string detail) {
  return {status, reasonPhrase(status), std::move(detail)};
}

Problem problemFrom(const std::exception& error) {
  if (const auto* api = dynamic_cast<const ApiError*>(&error)) {
    return makeProblem(api->status(), api->what());
  }
  if (const auto* engine_error = dynamic_cast<const engine::Error*>(&error)) {
    return makeProblem(statusFor(engine_error->kind()), engine_error->what());
  }
  return makeProblem(500, "internal error; see the server log");
}

}  // namespace towerscan::api
