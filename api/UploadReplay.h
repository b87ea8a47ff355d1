#pragma once
/// A repeated Idempotency-Key: the retry replays the first answer only when it is the same
/// upload (draft-ietf-httpapi-idempotency-key-header: a key names one request). Failures
/// throw ApiError.

#include "engine/io/ScanReader.h"
#include "storage/Store.h"

#include <httplib.h>

#include <cstdint>
#include <optional>
#include <string>

namespace towerscan::api {

/// Empty when `retry` names the first upload's tower, segment, units, register, design_x
/// and callback_url (each given alike or left out alike) and, when it gives them, order and
/// format; else the differing parameters ("segment, callback_url").
[[nodiscard]] std::string keyReuseProblem(const storage::NewScan& retry,
                                          std::optional<engine::ScanFormat> declared,
                                          const storage::ScanRow& first);

/// The SHA-256 of a repeated upload's file (the first file part of a multipart body), read
/// but not stored; 413 past `max_bytes`, 400 when the body is cut short.
[[nodiscard]] std::string bodySha256(const httplib::Request& req,
                                     const httplib::ContentReader& reader, std::uint64_t max_bytes);

/// Throws the 422 for a key first used for an upload with another `what`.
[[noreturn]] void refuseKeyReuse(const std::string& key, const std::string& what);

}  // namespace towerscan::api
