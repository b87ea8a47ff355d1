#include "api/Problem.h"

#include "engine/core/Error.h"
#include "storage/Database.h"
#include "storage/ScanFiles.h"

namespace towerscan::api {
namespace {

std::string reasonPhrase(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 409:
      return "Conflict";
    case 410:
      return "Gone";
    case 411:
      return "Length Required";
    case 412:
      return "Precondition Failed";
    case 413:
      return "Content Too Large";
    case 414:
      return "URI Too Long";
    case 415:
      return "Unsupported Media Type";
    case 422:
      return "Unprocessable Content";
    case 423:
      return "Locked";
    case 429:
      return "Too Many Requests";
    case 431:
      return "Request Header Fields Too Large";
    case 460:
      return "Checksum Mismatch";
    case 500:
      return "Internal Server Error";
    case 501:
      return "Not Implemented";
    case 503:
      return "Service Unavailable";
    case 507:
      return "Insufficient Storage";
    default:
      return "Error";
  }
}

int statusFor(engine::ErrorKind kind) {
  switch (kind) {
    case engine::ErrorKind::InvalidInput:
      return 422;
    case engine::ErrorKind::NotFound:
      return 404;
    case engine::ErrorKind::Unsupported:
      return 415;
    case engine::ErrorKind::Cancelled:
      return 409;
    case engine::ErrorKind::Internal:
      return 500;
  }
  return 500;
}

}  // namespace

std::string problemType(std::string_view slug) {
  return "urn:towerscan:problem:" + std::string(slug);
}

std::string_view statusSlug(int status) {
  switch (status) {
    case 400:
      return "bad-request";
    case 401:
      return "unauthorized";
    case 403:
      return "forbidden";
    case 404:
      return "not-found";
    case 405:
      return "method-not-allowed";
    case 408:
      return "upload-too-slow";
    case 409:
      return "conflict";
    case 410:
      return "gone";
    case 411:
      return "length-required";
    case 412:
      return "tus-version";
    case 413:
      return "too-large";
    case 414:
      return "uri-too-long";
    case 415:
      return "unsupported-media-type";
    case 422:
      return "unprocessable";
    case 423:
      return "upload-locked";
    case 429:
      return "too-many-requests";
    case 431:
      return "headers-too-large";
    case 460:
      return "checksum-mismatch";
    case 501:
      return "not-implemented";
    case 503:
      return "unavailable";
    case 507:
      return "disk-full";
    default:
      return "internal";
  }
}

nlohmann::json Problem::toJson() const {
  nlohmann::json doc = {{"type", type}, {"title", title}, {"status", status}, {"detail", detail}};
  if (!instance.empty()) doc["instance"] = instance;
  return doc;
}

Problem makeProblem(int status, std::string detail, std::string_view slug) {
  Problem problem;
  problem.status = status;
  problem.title = reasonPhrase(status);
  problem.detail = std::move(detail);
  problem.type = problemType(slug.empty() ? statusSlug(status) : slug);
  return problem;
}

Problem problemFrom(const std::exception& error) {
  if (const auto* api = dynamic_cast<const ApiError*>(&error)) {
    return makeProblem(api->status(), api->what(), api->slug());
  }
  if (const auto* engine_error = dynamic_cast<const engine::Error*>(&error)) {
    return makeProblem(statusFor(engine_error->kind()), engine_error->what());
  }
  // A full disk is the site's to fix, not a server fault: 507 wherever it strikes.
  if (const auto* db = dynamic_cast<const storage::DbError*>(&error); db && db->isFull()) {
    return makeProblem(507, "the database's disk is full; free space and retry");
  }
  if (const auto* file = dynamic_cast<const storage::FileError*>(&error); file && file->noSpace()) {
    return makeProblem(507, "the data disk is full; free space and retry");
  }
  return makeProblem(500, "internal error; see the server log");
}

}  // namespace towerscan::api
