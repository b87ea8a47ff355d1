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
#include "service/Webhooks.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <vector>

namespace towerscan::api {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// --- The request's parameters ----------------------------------------------------------

std::optional<engine::ScanFormat> parseFormat(const std::string& name) {
  return engine::formatFromExtension("upload." + name);
}

}  // namespace

UploadRequest uploadParameters(const httplib::Request& req) {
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
  return up;
}

namespace {

// Everything that can be checked before a byte of the body is read.
UploadRequest preflightUpload(const httplib::Request& req, ApiContext& ctx) {
  UploadRequest up = uploadParameters(req);
  if (const auto url = param(req, "callback_url")) {
    const std::string problem = service::callbackProblem(*url, ctx.options.webhook_allow);
    if (!problem.empty()) fail(422, problem, "callback-not-allowed");
    up.scan.callback_url = *url;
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

// --- Idempotency -----------------------------------------------------------------------

}  // namespace

nlohmann::json acceptedDocument(const storage::ScanCreation& ids, const storage::ScanRow& scan) {
  nlohmann::json links = {{"scan", scanLink(ids.scan_id)},
                          {"job", jobLink(ids.job_id)},
                          {"analysis", scanLink(ids.scan_id) + "/analysis"}};
  // A segment with an order is paired with its neighbours by automatic checks, listed here.
  if (scan.order) links["assembly_checks"] = scanChecksLink(ids.scan_id);
  return {{"scan_id", ids.scan_id},        {"job_id", ids.job_id},  {"format", scan.format},
          {"size_bytes", scan.size_bytes}, {"sha256", scan.sha256}, {"links", links}};
}

namespace {

// The 202 of an accepted upload, and of its replays (which say so).
void sendAccepted(httplib::Response& res, const storage::ScanCreation& ids,
                  const storage::ScanRow& scan, bool replay) {
  res.status = 202;
  res.set_header("Location", scanLink(ids.scan_id));
  if (replay) res.set_header("Idempotent-Replay", "true");
  res.set_content(dumpJson(acceptedDocument(ids, scan)), "application/json");
}

// A repeated Idempotency-Key: the first upload's answer again when the parameters and then
// the file (`same_file(first)`) agree; 422 naming what differs otherwise.
void answerRepeatedKey(httplib::Response& res, ApiContext& ctx, const UploadRequest& up,
                       const storage::ScanCreation& first_upload,
                       const std::function<bool(const storage::ScanRow&)>& same_file) {
  const storage::ScanRow first = requireScan(ctx.store, first_upload.scan_id);
  const std::string& key = *up.scan.idempotency_key;
  if (const std::string differs = keyReuseProblem(up.scan, up.declared, first); !differs.empty()) {
    refuseKeyReuse(key, differs);
  }
  if (!same_file(first)) refuseKeyReuse(key, "file (SHA-256)");
  sendAccepted(res, first_upload, first, true);
}

// --- Limits while streaming ------------------------------------------------------------

// The 507 for ENOSPC, EDQUOT, or EFBIG past the process's file-size limit (no room for
// the upload); nullopt for another file error.
std::optional<ApiError> diskFull(const storage::FileError& e) {
  if (!e.noSpace() && e.errorNumber() != EFBIG) return std::nullopt;
  return ApiError(507, "the disk is full; the partial upload was removed");
}

// Flushes and syncs a received file.
void finishUpload(storage::UploadFile& file) {
  try {
    file.finish();
  } catch (const storage::FileError& e) {
    if (const auto full = diskFull(e)) throw *full;
    throw;
  }
}

// Writes body bytes into the current file within the size and rate limits. A refusal
// mid-body (full disk, too large, too slow) is kept in `failure`; the body is then read
// on for a while, so a client still sending gets to read the answer instead of a reset
// connection, except after a 408.
class BodyStream {
 public:
  BodyStream(const ApiContext& ctx, storage::UploadFile& first) : ctx_(ctx), current_(&first) {}

  void writeTo(storage::UploadFile& file) { current_ = &file; }

  bool receive(const char* data, std::size_t size) {
    if (failure) {
      discarded_ += size;
      return failure->status() != 408 && discarded_ <= kMaxDrainBytes;
    }
    try {
      checkLimits(size);
      current_->write(data, size);
      total_ += size;
      return true;
    } catch (const ApiError& e) {
      failure = e;
    } catch (const storage::FileError& e) {
      failure = diskFull(e);
      if (!failure) throw;
    }
    return failure->status() != 408;
  }

  [[nodiscard]] std::uint64_t total() const { return total_; }

  std::optional<ApiError> failure;

 private:
  void checkLimits(std::size_t size) const {
    const ApiOptions& options = ctx_.options;
    checkUploadRate(options, total_, started_);
    if (total_ + size > options.max_upload_bytes) {
      fail(413, "the upload exceeds the limit of " + std::to_string(options.max_upload_bytes) +
                    " bytes");
    }
  }

  const ApiContext& ctx_;
  storage::UploadFile* current_;
  const Clock::time_point started_ = Clock::now();
  std::uint64_t total_ = 0;
  std::uint64_t discarded_ = 0;
};

// --- Multipart -------------------------------------------------------------------------

constexpr std::size_t kMaxStations = 64;

// A further station file of a multipart upload.
struct StationUpload {
  explicit StationUpload(const storage::FileStore& files) : file(files) {}
  storage::UploadFile file;
  std::optional<std::string> original_name;
  std::optional<engine::ScanFormat> declared;
};

// What the body held: the scan's file, and from a multipart body its further file parts
// (further stations of the same scan) and transform_N parts.
struct ReceivedBody {
  explicit ReceivedBody(const storage::FileStore& files) : file(files) {}
  storage::UploadFile file;
  std::vector<std::unique_ptr<StationUpload>> extra;
  std::map<std::int64_t, std::string> transforms;  // transform_N parts, N from 1
};

// Reads a multipart body's parts into `body`; false when the body was cut short or a
// part was refused (then `stream.failure` says why). Sets `saw_file` on the first file part.
bool readParts(const httplib::ContentReader& reader, const ApiContext& ctx, UploadRequest& up,
               BodyStream& stream, ReceivedBody& body, bool& saw_file) {
  bool in_file = false;
  std::string* in_transform = nullptr;
  return reader(
      [&](const httplib::MultipartFormData& part) {
        in_file = part.name == "file" || !part.filename.empty();
        in_transform = nullptr;
        if (!in_file && part.name.rfind("transform_", 0) == 0) {
          const std::string n = part.name.substr(10);
          if (n.empty() || n.size() > 4 || n.find_first_not_of("0123456789") != n.npos) {
            stream.failure = ApiError(400,
                                      "a transform part is named transform_N, N the station "
                                      "number from 1");
            return false;
          }
          in_transform = &body.transforms[std::stoll(n)];
        }
        if (in_file && saw_file) {
          if (body.extra.size() + 2 > kMaxStations) {
            stream.failure = ApiError(
                400, "at most " + std::to_string(kMaxStations) + " station files per scan");
            return false;
          }
          body.extra.push_back(std::make_unique<StationUpload>(ctx.data));
          stream.writeTo(body.extra.back()->file);
          if (!part.filename.empty()) {
            body.extra.back()->original_name = part.filename.substr(0, 255);
            body.extra.back()->declared = engine::formatFromExtension(part.filename);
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
            stream.failure = ApiError(400, "a transform part exceeds 4096 bytes");
            return false;
          }
          in_transform->append(data, size);
          return true;
        }
        return in_file ? stream.receive(data, size) : true;
      });
}

// Streams the whole body (a file, or multipart parts) into `body`; the refusals of a cut-off,
// refused or file-less body.
void receiveBody(const httplib::Request& req, const httplib::ContentReader& reader,
                 const ApiContext& ctx, UploadRequest& up, ReceivedBody& body) {
  BodyStream stream(ctx, body.file);
  bool saw_file = false;
  bool complete = false;
  if (req.is_multipart_form_data()) {
    complete = readParts(reader, ctx, up, stream, body, saw_file);
  } else {
    saw_file = true;
    complete =
        reader([&](const char* data, std::size_t size) { return stream.receive(data, size); });
  }
  countBytesIn(stream.total());
  if (stream.failure) throw *stream.failure;
  if (!complete) {
    fail(400,
         "the upload was interrupted after " + std::to_string(stream.total()) +
             " bytes (a shorter body than announced, a timeout or a malformed multipart body)");
  }
  if (!saw_file) fail(400, "the multipart body has no part named \"file\"");
}

// --- Formats ---------------------------------------------------------------------------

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

// How the refusals of one received file name it.
struct FileWords {
  std::string empty;                       // the 400 for an empty file
  std::string path_as;                     // what stands for its temporary path in reader messages
  std::string prefix;                      // before each 422 detail
  std::string declared_by;                 // how a mismatch names the declared format
  bool unreadable_names_declared = false;  // "the file is not a ply scan: …"
};

// The format of a received file: declared or sniffed, and agreeing. 400 when empty, 422
// when unreadable or not what was declared.
engine::ScanFormat receivedFormat(storage::UploadFile& file,
                                  std::optional<engine::ScanFormat> declared,
                                  const FileWords& words) {
  if (file.size() == 0) fail(400, words.empty);
  finishUpload(file);
  engine::ScanFormat sniffed;
  try {
    sniffed = engine::sniffFormat(file.path());
  } catch (const engine::Error& e) {
    const std::string reason = storage::scrubPath(e.what(), file.path().string(), words.path_as);
    if (declared && words.unreadable_names_declared) {
      fail(422,
           "the file is not a " + std::string(engine::formatName(*declared)) + " scan: " + reason);
    }
    fail(422, words.prefix + reason);
  }
  if (declared && !compatible(*declared, sniffed)) {
    fail(422, words.prefix + words.declared_by + " " + std::string(engine::formatName(*declared)) +
                  " but the content is " + std::string(engine::formatName(sniffed)));
  }
  return declared ? *declared : sniffed;
}

// The station rows of a multi-station upload (paths are set by Store::createScan); empty
// for a single file without a transform. Transforms are checked here, so that a non-rigid
// one is refused before anything is stored.
std::vector<storage::StationFileRow> checkStations(const UploadRequest& up, ReceivedBody& body) {
  if (body.extra.empty() && body.transforms.empty()) return {};
  const std::int64_t count = static_cast<std::int64_t>(body.extra.size()) + 1;
  std::vector<storage::StationFileRow> rows;
  rows.push_back({1, "", up.scan.format, up.scan.original_name, up.scan.size_bytes, up.scan.sha256,
                  std::nullopt});
  for (std::size_t i = 0; i < body.extra.size(); ++i) {
    const std::string what = "station " + std::to_string(i + 2);
    StationUpload& station = *body.extra[i];
    const engine::ScanFormat format =
        receivedFormat(station.file, station.declared,
                       {what + " is empty", "the file", what + ": ", "its name says", false});
    rows.push_back({static_cast<std::int64_t>(i + 2), "", std::string(engine::formatName(format)),
                    station.original_name, static_cast<std::int64_t>(station.file.size()),
                    station.file.sha256(), std::nullopt});
  }
  const double mm_per_unit = up.scan.units == "m" ? 1000.0 : 1.0;
  for (const auto& [n, text] : body.transforms) {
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

// The scan's own file: its checked format, size and SHA-256.
void describeScanFile(UploadRequest& up, storage::UploadFile& file) {
  const engine::ScanFormat format = receivedFormat(
      file, up.declared, {"the upload is empty", "the upload", "", "format says", true});
  up.scan.format = engine::formatName(format);
  up.scan.size_bytes = static_cast<std::int64_t>(file.size());
  up.scan.sha256 = file.sha256();
}

// Stores the checked scan and its files and answers 202 (a replay when the key was used).
void storeScan(httplib::Response& res, ApiContext& ctx, const UploadRequest& up,
               const storage::ReceivedFiles& files) {
  const storage::ScanCreation created = ctx.store.createScan(up.scan, files);
  if (created.outcome != storage::ScanCreation::Outcome::Created) {
    // A concurrent upload with the same key won: answer as it did.
    answerRepeatedKey(res, ctx, up, created, [&](const storage::ScanRow&) {
      return created.outcome == storage::ScanCreation::Outcome::Replayed;
    });
    return;
  }
  if (ctx.wake_workers) ctx.wake_workers();
  sendAccepted(res, created, requireScan(ctx.store, created.scan_id), false);
}

}  // namespace

void checkUploadRate(const ApiOptions& options, std::uint64_t received,
                     std::chrono::steady_clock::time_point started) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (seconds > options.upload_rate_grace_s &&
      static_cast<double>(received) / seconds <
          static_cast<double>(options.min_upload_bytes_per_s)) {
    fail(408, "the upload is too slow: " + std::to_string(received) + " bytes in " +
                  std::to_string(static_cast<int>(seconds)) + " s (at least " +
                  std::to_string(options.min_upload_bytes_per_s) + " bytes/s)");
  }
}

UploadSlot::UploadSlot(httplib::Response& res, ApiContext& ctx) : counter_(ctx.active_uploads) {
  const int limit = ctx.options.max_concurrent_uploads;
  if (counter_.fetch_add(1) >= limit) {
    counter_.fetch_sub(1);
    res.set_header("Retry-After", "5");
    throw ApiError(503,
                   "too many uploads at once (limit " + std::to_string(limit) + "); retry shortly");
  }
}

UploadSlot::~UploadSlot() {
  counter_.fetch_sub(1);
}

void storeScanFile(httplib::Response& res, ApiContext& ctx, UploadRequest& up,
                   storage::UploadFile& file) {
  describeScanFile(up, file);
  storeScan(res, ctx, up, {&file, {}, {}});
}

void receiveUpload(const httplib::Request& req, httplib::Response& res,
                   const httplib::ContentReader& reader, ApiContext& ctx) {
  UploadRequest up = preflightUpload(req, ctx);
  if (up.scan.idempotency_key) {
    if (const auto first = ctx.store.scanForKey(*up.scan.idempotency_key)) {
      // Read the repeated body: the client can then read the answer, and a different file
      // under the same key is refused rather than silently dropped.
      answerRepeatedKey(res, ctx, up, *first, [&](const storage::ScanRow& row) {
        return bodySha256(req, reader, ctx.options.max_upload_bytes) == row.sha256;
      });
      return;
    }
  }
  const UploadSlot slot(res, ctx);
  ReceivedBody body(ctx.data);
  receiveBody(req, reader, ctx, up, body);
  describeScanFile(up, body.file);
  storage::ReceivedFiles files{&body.file, checkStations(up, body), {}};
  for (auto& station : body.extra) files.station_files.push_back(&station->file);
  storeScan(res, ctx, up, files);
}

}  // namespace towerscan::api
