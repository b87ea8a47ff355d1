#pragma once
/// POST and PUT /api/v1/scans: streams the scan file(s) to disk within the size, rate and
/// concurrency limits, checks their format, stores the scan and queues its analysis.
/// A repeated Idempotency-Key replays the first answer (api/UploadReplay.h).

#include "api/ApiContext.h"
#include "engine/io/ScanReader.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <optional>

namespace towerscan::api {

/// An upload's parameters, checked before a byte of its file is read.
struct UploadRequest {
  storage::NewScan scan;
  std::optional<engine::ScanFormat> declared;
};

/// The query parameters of PUT /scans (tower, segment, units, order, format, register,
/// design_x) and the Idempotency-Key header, checked; 400 naming the first bad one.
[[nodiscard]] UploadRequest uploadParameters(const httplib::Request& req);

/// 408 when, past upload_rate_grace_s, `received` bytes since `started` are slower than
/// min_upload_bytes_per_s: a slow drip cannot hold a connection forever.
void checkUploadRate(const ApiOptions& options, std::uint64_t received,
                     std::chrono::steady_clock::time_point started);

/// One of max_concurrent_uploads streams at once, held while the object lives; 503 with
/// Retry-After when all are taken.
class UploadSlot {
 public:
  UploadSlot(httplib::Response& res, ApiContext& ctx);
  ~UploadSlot();
  UploadSlot(const UploadSlot&) = delete;
  UploadSlot& operator=(const UploadSlot&) = delete;

 private:
  std::atomic<int>& counter_;
};

/// The body of an accepted upload's 202: scan and job ids, format, size, SHA-256, links.
[[nodiscard]] nlohmann::json acceptedDocument(const storage::ScanCreation& ids,
                                              const storage::ScanRow& scan);

/// A single received file becomes a scan as PUT /scans makes one: its format checked (400
/// empty, 422 unreadable or not the declared format), stored with its SHA-256 and the job
/// queued; `res` gets the 202, or the replay of a used Idempotency-Key (422 for another file).
void storeScanFile(httplib::Response& res, ApiContext& ctx, UploadRequest& up,
                   storage::UploadFile& file);

void receiveUpload(const httplib::Request& req, httplib::Response& res,
                   const httplib::ContentReader& body, ApiContext& ctx);

}  // namespace towerscan::api
