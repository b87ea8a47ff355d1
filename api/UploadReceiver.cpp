#include "api/UploadReceiver.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Middleware.h"
#include "api/Problem.h"
#include "api/RequestBodies.h"
#include "api/Text.h"
#include "api/UploadReplay.h"
#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <chrono>
#include <map>
#include <memory>
#include <vector>

namespace towerscan::api {
namespace {

using nlohmann::json;
using storage::Id;
using Clock = std::chrono::steady_clock;

struct UploadRequest {
  storage::NewScan scan;
  std::optional<engine::ScanFormat> declared;
};

std::optional<engine::ScanFormat> parseFormat(const std::string& name) {
  return engine::formatFromExtension("upload." + name);
}

bool isText(engine::ScanFormat f) {
  return f == engine::ScanFormat::Xyz || f == engine::ScanFormat::Pts ||
         f == engine::ScanFormat::Csv;
}

bool compatible(engine::ScanFormat declared, engine::ScanFormat sniffed) {
  if (declared == sniffed) return true;
  if (isText(declared) && isText(sniffed)) return true;
  const auto las = [](engine::ScanFormat f) {
    return f == engine::ScanFormat::Las || f == engine::ScanFormat::Laz;
  };
  return las(declared) && las(sniffed);
}

// Everything that can be checked before a byte of the body is read.
UploadRequest preflightUpload(const httplib::Request& req, ApiContext& ctx) {
  UploadRequest up;
  const auto tower = param(req, "tower");
  const auto segment = param(req, "segment");
  for (const auto& [field, value] : {std::pair{"tower", &tower}, std::pair{"segment", &segment}}) {
    if (const std::string problem = nameProblem(field, *value); !problem.empty())
      fail(400, problem);
  }
  up.scan.tower = *tower;
  up.scan.segment = *segment;
  const auto units = param(req, "units");
  if (!units) fail(400, "units is required (mm or m)");
  if (*units != "mm" && *units != "m") fail(400, "units must be mm or m");
  up.scan.units = *units;
  if (req.has_param("order")) up.scan.order = intParam(req, "order", 0, -1000000, 1000000);
  if (const auto format = param(req, "format")) {
    up.declared = parseFormat(*format);
    if (!up.declared) {
      fail(400, "format must be one of ply, pcd, xyz, pts, csv, ptx, las, laz, e57");
    }
  }
  if (req.has_header("Idempotency-Key")) {
    const std::string key = req.get_header_value("Idempotency-Key");
    if (key.empty() || key.size() > 200) fail(400, "Idempotency-Key must be 1 to 200 characters");
    for (const char c : key) {
      if (c < 0x21 || c > 0x7E) fail(400, "Idempotency-Key must be printable ASCII");
    }
    up.scan.idempotency_key = key;
  }
  if (req.has_header("Content-Length")) {
    const auto length = req.get_header_value<std::uint64_t>("Content-Length");
    if (length > ctx.options.max_upload_bytes) {
      fail(413, "the upload is " + std::to_string(length) + " bytes; the limit is " +
                    std::to_string(ctx.options.max_upload_bytes));
    }
    if (length + ctx.options.min_free_bytes > ctx.data.freeBytes()) {
      fail(507, "not enough free disk space for a " + std::to_string(length) + "-byte upload");
    }
  }
  return up;
}

// Engine messages name the temporary file; clients see "the upload" instead.
std::string scrub(std::string message, const std::string& path, const std::string& replacement) {
  for (std::size_t at = message.find(path); at != std::string::npos; at = message.find(path, at)) {
    message.replace(at, path.size(), replacement);
    at += replacement.size();
  }
  return message;
}

void replay(httplib::Response& res, const storage::StoredResponse& stored) {
  res.status = stored.status;
  res.set_header("Location", scanLink(stored.scan_id));
  res.set_header("Idempotent-Replay", "true");
  res.set_content(stored.body, "application/json");
}
// ENOSPC, EDQUOT, or EFBIG past the process's file-size limit: no room for the upload.
bool outOfSpace(const storage::FileError& e) {
  return e.noSpace() || e.errorNumber() == EFBIG;
}

// Flushes and syncs a received file; a full disk (or file-size limit) answers 507.
void finishUpload(storage::UploadFile& file) {
  try {
    file.finish();
  } catch (const storage::FileError& e) {
    if (outOfSpace(e)) fail(507, "the disk is full; the partial upload was removed");
    throw;
  }
}

class UploadSlot {
 public:
  explicit UploadSlot(std::atomic<int>& counter, int limit) : counter_(counter) {
    if (counter_.fetch_add(1) >= limit) {
      counter_.fetch_sub(1);
      throw ApiError(
          503, "too many uploads at once (limit " + std::to_string(limit) + "); retry shortly");
    }
  }
  ~UploadSlot() { counter_.fetch_sub(1); }
  UploadSlot(const UploadSlot&) = delete;
  UploadSlot& operator=(const UploadSlot&) = delete;

 private:
  std::atomic<int>& counter_;
};

constexpr std::size_t kMaxStations = 64;

// A further station file of a multipart upload.
struct StationUpload {
  explicit StationUpload(const storage::DataDir& dir) : file(dir) {}
  storage::UploadFile file;
  std::optional<std::string> original_name;
  std::optional<engine::ScanFormat> declared;
};

// The format of a received station file, as for the first: declared or sniffed, and
// agreeing. Throws ApiError 422 naming the station.
engine::ScanFormat stationFormat(storage::UploadFile& file,
                                 std::optional<engine::ScanFormat> declared,
                                 const std::string& what) {
  if (file.size() == 0) fail(400, what + " is empty");
  finishUpload(file);
  engine::ScanFormat sniffed;
  try {
    sniffed = engine::sniffFormat(file.path());
  } catch (const engine::Error& e) {
    fail(422, what + ": " + scrub(e.what(), file.path().string(), "the file"));
  }
  if (declared && !compatible(*declared, sniffed)) {
    fail(422, what + ": its name says " + std::string(engine::formatName(*declared)) +
                  " but the content is " + std::string(engine::formatName(sniffed)));
  }
  return declared ? *declared : sniffed;
}

// The station rows of a multi-station upload (paths are set when the scan id is known);
// empty for a single file without a transform. Transforms are checked here, so that a
// non-rigid one is refused before anything is stored.
std::vector<storage::StationFileRow> checkStations(
    const UploadRequest& up, const std::vector<std::unique_ptr<StationUpload>>& extra,
    const std::map<std::int64_t, std::string>& transforms) {
  if (extra.empty() && transforms.empty()) return {};
  const std::int64_t count = static_cast<std::int64_t>(extra.size()) + 1;
  std::vector<storage::StationFileRow> rows;
  rows.push_back({1, "", up.scan.format, up.scan.original_name, up.scan.size_bytes, up.scan.sha256,
                  std::nullopt});
  for (std::size_t i = 0; i < extra.size(); ++i) {
    const std::string what = "station " + std::to_string(i + 2);
    const engine::ScanFormat format = stationFormat(extra[i]->file, extra[i]->declared, what);
    rows.push_back({static_cast<std::int64_t>(i + 2), "", std::string(engine::formatName(format)),
                    extra[i]->original_name, static_cast<std::int64_t>(extra[i]->file.size()),
                    extra[i]->file.sha256(), std::nullopt});
  }
  const double mm_per_unit = up.scan.units == "m" ? 1000.0 : 1.0;
  for (const auto& [n, text] : transforms) {
    if (n < 1 || n > count) {
      fail(400, "transform_" + std::to_string(n) + " names no station (the upload has " +
                    std::to_string(count) + ")");
    }
    const std::string what = "transform_" + std::to_string(n);
    storage::Transform& row_major = rows[static_cast<std::size_t>(n - 1)].transform.emplace();
    Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(row_major.data()) =
        parseStationTransform(text, what, mm_per_unit);
  }
  return rows;
}

}  // namespace

void receiveUpload(const httplib::Request& req, httplib::Response& res,
                   const httplib::ContentReader& reader, ApiContext& ctx) {
  UploadRequest up = preflightUpload(req, ctx);
  if (const auto design_x = param(req, "design_x")) {
    if (!service::parseDesignX(*design_x))
      fail(400,
           "design_x must be three numbers x,y,z (not all zero): the segment's design x "
           "direction in the scan frame");
    up.scan.design_x = *design_x;
  }
  if (const auto method = param(req, "register")) {
    if (*method != "none" && *method != "icp") fail(400, "register must be none or icp");
    up.scan.register_method = *method;
  }
  if (up.scan.idempotency_key) {
    if (const auto stored = ctx.store.responseForKey(*up.scan.idempotency_key)) {
      const storage::ScanRow first = requireScan(ctx.store, stored->scan_id);
      if (const std::string differs = keyReuseProblem(up.scan, up.declared, first);
          !differs.empty()) {
        refuseKeyReuse(*up.scan.idempotency_key, differs);
      }
      // Read the repeated body: the client can then read the answer, and a different file
      // under the same key is refused rather than silently dropped.
      if (bodySha256(req, reader, ctx.options.max_upload_bytes) != first.sha256) {
        refuseKeyReuse(*up.scan.idempotency_key, "file (SHA-256)");
      }
      replay(res, *stored);
      return;
    }
  }
  std::optional<UploadSlot> slot;
  try {
    slot.emplace(ctx.active_uploads, ctx.options.max_concurrent_uploads);
  } catch (const ApiError&) {
    res.set_header("Retry-After", "5");
    throw;
  }
  storage::UploadFile file(ctx.data);
  // A multipart upload's further file parts are further stations of the same scan.
  std::vector<std::unique_ptr<StationUpload>> extra;
  std::map<std::int64_t, std::string> transforms;  // transform_N parts, N from 1
  storage::UploadFile* current = &file;
  std::uint64_t total = 0;
  std::optional<ApiError> failure;
  const auto started = Clock::now();
  std::uint64_t discarded = 0;
  const auto receive = [&](const char* data, std::size_t size) {
    // Refused mid-body (full disk, too large): read on for a while, so a client that is
    // still sending gets to read the answer instead of a reset connection.
    if (failure) {
      discarded += size;
      return failure->status() != 408 && discarded <= kMaxDrainBytes;
    }
    try {
      const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
      if (seconds > ctx.options.upload_rate_grace_s &&
          static_cast<double>(total) / seconds <
              static_cast<double>(ctx.options.min_upload_bytes_per_s)) {
        fail(408, "the upload is too slow: " + std::to_string(total) + " bytes in " +
                      std::to_string(static_cast<int>(seconds)) + " s (at least " +
                      std::to_string(ctx.options.min_upload_bytes_per_s) + " bytes/s)");
      }
      if (total + size > ctx.options.max_upload_bytes) {
        fail(413, "the upload exceeds the limit of " +
                      std::to_string(ctx.options.max_upload_bytes) + " bytes");
      }
      current->write(data, size);
      total += size;
      return true;
    } catch (const ApiError& e) {
      failure = e;
    } catch (const storage::FileError& e) {
      if (!outOfSpace(e)) throw;
      failure = ApiError(507, "the disk is full; the partial upload was removed");
    }
    return failure->status() != 408;
  };

  bool complete = false;
  bool saw_file = false;
  if (req.is_multipart_form_data()) {
    bool in_file = false;
    std::string* in_transform = nullptr;
    complete = reader(
        [&](const httplib::MultipartFormData& part) {
          in_file = part.name == "file" || !part.filename.empty();
          in_transform = nullptr;
          if (!in_file && part.name.rfind("transform_", 0) == 0) {
            const std::string n = part.name.substr(10);
            if (n.empty() || n.size() > 4 || n.find_first_not_of("0123456789") != n.npos) {
              failure = ApiError(400,
                                 "a transform part is named transform_N, N the station "
                                 "number from 1");
              return false;
            }
            in_transform = &transforms[std::stoll(n)];
          }
          if (in_file && saw_file) {
            if (extra.size() + 2 > kMaxStations) {
              failure = ApiError(
                  400, "at most " + std::to_string(kMaxStations) + " station files per scan");
              return false;
            }
            extra.push_back(std::make_unique<StationUpload>(ctx.data));
            current = &extra.back()->file;
            if (!part.filename.empty()) {
              extra.back()->original_name = part.filename.substr(0, 255);
              extra.back()->declared = engine::formatFromExtension(part.filename);
            }
          } else if (in_file) {
            saw_file = true;
            if (!part.filename.empty()) {
              up.scan.original_name = part.filename.substr(0, 255);
              if (!up.declared) up.declared = engine::formatFromExtension(part.filename);
            }
          }
          return true;
        },
        [&](const char* data, std::size_t size) {
          if (in_transform) {
            if (in_transform->size() + size > 4096) {
              failure = ApiError(400, "a transform part exceeds 4096 bytes");
              return false;
            }
            in_transform->append(data, size);
            return true;
          }
          return in_file ? receive(data, size) : true;
        });
  } else {
    saw_file = true;
    complete = reader(receive);
  }
  countBytesIn(total);
  if (failure) {
    throw *failure;
  }
  if (!complete) {
    fail(400,
         "the upload was interrupted after " + std::to_string(total) +
             " bytes (a shorter body than announced, a timeout or a malformed multipart body)");
  }
  if (!saw_file) fail(400, "the multipart body has no part named \"file\"");
  if (file.size() == 0) fail(400, "the upload is empty");
  finishUpload(file);

  engine::ScanFormat sniffed;
  try {
    sniffed = engine::sniffFormat(file.path());
  } catch (const engine::Error& e) {
    const std::string reason = scrub(e.what(), file.path().string(), "the upload");
    if (up.declared) {
      fail(422, "the file is not a " + std::string(engine::formatName(*up.declared)) +
                    " scan: " + reason);
    }
    fail(422, reason);
  }
  if (up.declared && !compatible(*up.declared, sniffed)) {
    fail(422, "format says " + std::string(engine::formatName(*up.declared)) +
                  " but the content is " + std::string(engine::formatName(sniffed)));
  }
  const engine::ScanFormat format = up.declared ? *up.declared : sniffed;
  up.scan.format = engine::formatName(format);
  up.scan.size_bytes = static_cast<std::int64_t>(file.size());
  up.scan.sha256 = file.sha256();
  const std::vector<storage::StationFileRow> stations = checkStations(up, extra, transforms);

  std::pair<Id, Id> ids;
  std::string body;
  try {
    ids = ctx.store.createScan(
        up.scan,
        [&](Id scan_id) {
          file.moveTo(ctx.data.scanPath(scan_id, up.scan.format));
          return storage::DataDir::storedScanPath(scan_id, up.scan.format);
        },
        [&](Id scan_id, Id job_id) {
          body = dumpJson({{"scan_id", scan_id},
                           {"job_id", job_id},
                           {"format", up.scan.format},
                           {"size_bytes", up.scan.size_bytes},
                           {"sha256", up.scan.sha256},
                           {"links",
                            {{"scan", scanLink(scan_id)},
                             {"job", jobLink(job_id)},
                             {"analysis", scanLink(scan_id) + "/analysis"}}}});
          return std::pair{202, body};
        },
        [&](Id scan_id) {
          std::vector<storage::StationFileRow> rows = stations;
          for (auto& row : rows) {
            std::string extension;
            if (row.index > 1) {
              extension = 's';
              extension += std::to_string(row.index);
              extension += '.';
            }
            extension += row.format;
            row.path = storage::DataDir::storedScanPath(scan_id, extension);
            if (row.index > 1)
              extra[static_cast<std::size_t>(row.index - 2)]->file.moveTo(
                  ctx.data.resolve(row.path));
          }
          return rows;
        });
  } catch (const storage::DbError& e) {
    // A concurrent upload with the same key won: answer as it did.
    if (e.isConstraint() && up.scan.idempotency_key) {
      if (const auto stored = ctx.store.responseForKey(*up.scan.idempotency_key)) {
        const storage::ScanRow first = requireScan(ctx.store, stored->scan_id);
        if (const std::string differs = keyReuseProblem(up.scan, up.declared, first);
            !differs.empty()) {
          refuseKeyReuse(*up.scan.idempotency_key, differs);
        }
        if (up.scan.sha256 != first.sha256) {
          refuseKeyReuse(*up.scan.idempotency_key, "file (SHA-256)");
        }
        replay(res, *stored);
        return;
      }
    }
    throw;
  }
  file.keep();
  for (auto& station : extra) station->file.keep();
  if (ctx.wake_workers) ctx.wake_workers();
  res.status = 202;
  res.set_header("Location", scanLink(ids.first));
  res.set_content(body, "application/json");
}

}  // namespace towerscan::api
