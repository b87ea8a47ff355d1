#include "api/Http.h"

#include "api/Checks.h"
#include "api/Dashboard.h"
#include "api/HttpSupport.h"
#include "api/Metrics.h"
#include "api/MetricsHandler.h"
#include "api/PlotRoutes.h"
#include "api/Problem.h"
#include "api/ReportJson.h"
#include "api/RequestBodies.h"
#include "api/RequestChecks.h"
#include "api/Routes.h"
#include "api/ScanRoutes.h"
#include "api/Text.h"
#include "api/UploadReplay.h"
#include "engine/core/Error.h"
#include "engine/io/ScanReader.h"
#include "storage/Sha256.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <map>
#include <memory>
#include <random>
#include <regex>
#include <stdexcept>

namespace towerscan::api {
namespace {

using nlohmann::json;
using storage::Id;
using Clock = std::chrono::steady_clock;

// Per-thread state of the request being served: httplib runs a request start to end on
// one thread, and its hooks (expect, pre-routing, error, logger) get no shared slot.
struct RequestState {
  bool active = false;
  std::string id;
  Clock::time_point start;
  std::uint64_t bytes_in = 0;
};
thread_local RequestState t_request;

std::string randomId() {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(rng()));
  return text;
}

void beginRequest(httplib::Response& res) {
  if (!t_request.active) {
    t_request = {true, randomId(), Clock::now(), 0};
  }
  if (!res.has_header("X-Request-Id")) res.set_header("X-Request-Id", t_request.id);
}

json optionalJson(const std::optional<std::string>& v) {
  return v ? json(*v) : json(nullptr);
}

json jobJson(const storage::JobRow& job) {
  json links = {{"self", jobLink(job.id)}, {"scan", scanLink(job.scan_id)}};
  if (job.state == storage::JobState::Succeeded)
    links["analysis"] = scanLink(job.scan_id) + "/analysis";
  if (job.state == storage::JobState::Failed || job.state == storage::JobState::Cancelled) {
    links["retry"] = jobLink(job.id) + "/retry";
  }
  return {{"id", job.id},
          {"scan_id", job.scan_id},
          {"state", storage::jobStateName(job.state)},
          {"stage", job.stage},
          {"progress", job.progress},
          {"error", optionalJson(job.error)},
          {"attempts", job.attempts},
          {"cancel_requested", job.cancel_requested},
          {"created_at", job.created_at},
          {"started_at", optionalJson(job.started_at)},
          {"finished_at", optionalJson(job.finished_at)},
          {"updated_at", job.updated_at},
          {"links", links}};
}

json scanSummary(storage::Store& store, const storage::ScanRow& scan) {
  const auto job = store.latestJobOfScan(scan.id);
  json doc = {{"id", scan.id},
              {"tower", scan.tower},
              {"segment", scan.segment},
              {"order", scan.order ? json(*scan.order) : json(nullptr)},
              {"units", scan.units},
              {"format", scan.format},
              {"size_bytes", scan.size_bytes},
              {"sha256", scan.sha256},
              {"original_name", optionalJson(scan.original_name)},
              {"created_at", scan.created_at},
              {"state", job ? std::string(storage::jobStateName(job->state)) : "unknown"}};
  doc["job"] = job ? jobJson(*job) : json(nullptr);
  doc["links"] = {{"self", scanLink(scan.id)},
                  {"analysis", scanLink(scan.id) + "/analysis"},
                  {"upper_contour", scanLink(scan.id) + "/faces/upper/contour"},
                  {"lower_contour", scanLink(scan.id) + "/faces/lower/contour"}};
  if (job) doc["links"]["job"] = jobLink(job->id);
  return doc;
}

// --- Uploads ---------------------------------------------------------------------------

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

// Not worth reading more of a refused body: the leftover bytes then fail to parse as a
// request and httplib ends the connection.
constexpr std::uint64_t kMaxDrainBytes = std::uint64_t{64} << 20;

// Reads and discards the rest of a body, so that a refused request leaves the
// keep-alive connection at the start of the next request.
// A chunked body announces no length: it is read up to the same bound, and the reader's
// false then ends the connection.
// Returns false when the rest was not read: the connection must then close.
bool drainBody(const httplib::Request& req, const httplib::ContentReader& reader) {
  if (req.get_header_value<std::uint64_t>("Content-Length") > kMaxDrainBytes) return false;
  std::uint64_t seen = 0;
  const auto discard = [&seen](const char*, std::size_t size) {
    seen += size;
    return seen <= kMaxDrainBytes;
  };
  if (req.is_multipart_form_data()) {
    return reader([](const httplib::MultipartFormData&) { return true; }, discard);
  }
  return reader(discard);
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
    (void)parseStationTransform(text, what, mm_per_unit);
    rows[static_cast<std::size_t>(n - 1)].transform_json = json::parse(text).dump();
  }
  return rows;
}

void handleUpload(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader& reader, ApiContext& ctx) {
  UploadRequest up = preflightUpload(req, ctx);
  if (const auto design_x = param(req, "design_x")) {
    if (!parseDesignX(*design_x))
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
  t_request.bytes_in = total;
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

// --- JSON bodies -------------------------------------------------------------------------

// The body text within max_json_bytes; api/RequestBodies parses it.
std::string readJsonBody(const httplib::ContentReader& reader, const ApiContext& ctx) {
  std::string text;
  bool too_large = false;
  std::uint64_t seen = 0;
  const bool ok = reader([&](const char* data, std::size_t size) {
    seen += size;
    if (too_large || text.size() + size > ctx.options.max_json_bytes) {
      // Read on for a while, so a client still sending gets to read the 413.
      too_large = true;
      text.clear();
      return seen <= kMaxDrainBytes;
    }
    text.append(data, size);
    return true;
  });
  if (too_large) {
    fail(413, "the JSON body exceeds " + std::to_string(ctx.options.max_json_bytes) + " bytes");
  }
  if (!ok) fail(400, "the body was interrupted");
  return text;
}

// --- Handlers ---------------------------------------------------------------------------

using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;
using ReaderHandler =
    std::function<void(const httplib::Request&, httplib::Response&, const httplib::ContentReader&)>;

// The tolerance of a tower's checks: its own, else the server's default.
double towerTolerance(ApiContext& ctx, const std::string& name) {
  const auto tower = ctx.store.tower(name);
  return tower && tower->tolerance_mm ? *tower->tolerance_mm : ctx.options.check_tolerance_mm;
}

json towerToleranceJson(const storage::TowerRow& tower, const ApiContext& ctx) {
  return {{"tolerance_mm", tower.tolerance_mm.value_or(ctx.options.check_tolerance_mm)},
          {"tolerance_source", tower.tolerance_mm ? "tower" : "server"}};
}

// PUT /api/v1/towers/{tower}: the tolerance of the tower's checks from now on.
void putTower(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& reader, ApiContext& ctx) {
  const std::string name = towerParam(req);
  if (const std::string problem = nameProblem("tower", name); !problem.empty()) fail(400, problem);
  if (!isJsonMediaType(req.get_header_value("Content-Type"))) {
    fail(415, "the body must be sent as Content-Type: application/json");
  }
  const TowerRequest request = parseTowerRequest(readJsonBody(reader, ctx));
  const storage::TowerRow tower = ctx.store.setTowerTolerance(name, request.tolerance_mm);
  json doc = {{"name", tower.name}, {"segments", tower.segments}, {"created_at", tower.created_at}};
  doc.update(towerToleranceJson(tower, ctx));
  sendJson(res, 200, doc);
}

void createCheck(const httplib::Request& req, httplib::Response& res,
                 const httplib::ContentReader& reader, ApiContext& ctx) {
  // A browser sends text/plain across sites without asking (a CORS "simple" request).
  if (!isJsonMediaType(req.get_header_value("Content-Type"))) {
    fail(415, "the body must be sent as Content-Type: application/json");
  }
  const CheckRequest request = parseCheckRequest(readJsonBody(reader, ctx));
  const Id upper = request.upper_scan;
  const Id lower = request.lower_scan;
  std::vector<storage::ScanRow> scans;
  for (const Id id : {upper, lower}) {
    const auto scan = ctx.store.scan(id);
    if (!scan) fail(422, "scan " + std::to_string(id) + " does not exist");
    scans.push_back(*scan);
  }
  if (scans[0].tower != scans[1].tower) {
    fail(422, "scan " + std::to_string(upper) + " is of tower \"" + scans[0].tower +
                  "\" and scan " + std::to_string(lower) + " of tower \"" + scans[1].tower +
                  "\": a check pairs two segments of one tower");
  }
  const double tolerance = request.tolerance_mm.value_or(towerTolerance(ctx, scans[0].tower));
  if (scans[0].segment_id == scans[1].segment_id) {
    fail(422, "scans " + std::to_string(upper) + " and " + std::to_string(lower) +
                  " are both of segment \"" + scans[0].segment +
                  "\": a check pairs two different segments");
  }
  const Id id = ctx.store.createCheck(upper, lower, tolerance, false,
                                      {request.mode, request.rule, request.contact_gap_mm});
  const storage::CheckRow check =
      runCheck(ctx.store, *ctx.store.check(id), ctx.options.analysis, ctx.options.execution);
  res.set_header("Location", checkLink(id));
  if (check.state == "failed") {
    Problem problem = makeProblem(422, check.error.value_or("the check failed"));
    problem.instance = checkLink(id);
    sendProblem(res, problem);
    return;
  }
  if (check.state == "succeeded") {
    sendJson(res, 201, checkJson(ctx.store, check));
    return;
  }
  sendJson(res, 202, {{"id", id}, {"state", check.state}, {"links", {{"self", checkLink(id)}}}});
}

void listJobs(const httplib::Request& req, httplib::Response& res, ApiContext& ctx) {
  std::optional<storage::JobState> state;
  if (const auto text = param(req, "state")) {
    state = storage::parseJobState(*text);
    if (!state) fail(400, "state must be queued, running, succeeded, failed or cancelled");
  }
  const std::int64_t limit = intParam(req, "limit", 50, 1, 500);
  const std::int64_t offset = intParam(req, "offset", 0, 0, std::int64_t{1} << 40);
  json jobs = json::array();
  for (const auto& job : ctx.store.jobs(state, limit, offset)) jobs.push_back(jobJson(job));
  const std::int64_t total = ctx.store.countJobs(state);
  const std::string query =
      state ? "state=" + std::string(storage::jobStateName(*state)) + "&" : "";
  json links = {{"self", "/api/v1/jobs?" + query + "limit=" + std::to_string(limit) +
                             "&offset=" + std::to_string(offset)}};
  links["next"] = offset + limit < total
                      ? json("/api/v1/jobs?" + query + "limit=" + std::to_string(limit) +
                             "&offset=" + std::to_string(offset + limit))
                      : json(nullptr);
  sendJson(
      res, 200,
      {{"jobs", jobs}, {"total", total}, {"limit", limit}, {"offset", offset}, {"links", links}});
}

void cancelJob(const httplib::Request& req, httplib::Response& res, ApiContext& ctx) {
  const Id id = idParam(req);
  switch (ctx.store.requestCancel(id)) {
    case storage::JobChange::NotFound:
      fail(404, "job " + std::to_string(id) + " does not exist");
    case storage::JobChange::WrongState: {
      const auto job = ctx.store.job(id);
      fail(409, "job " + std::to_string(id) + " is already " +
                    std::string(storage::jobStateName(job->state)));
    }
    case storage::JobChange::Done:
      break;
  }
  const auto job = ctx.store.job(id);
  if (job->state == storage::JobState::Cancelled) {
    // Checks waiting for this scan's analysis fail with the reason instead of waiting.
    for (const auto& check : ctx.store.unfinishedChecks(job->scan_id)) {
      (void)runCheck(ctx.store, check, ctx.options.analysis, ctx.options.execution);
    }
  }
  // A running job stops at its next stage boundary: accepted, not done.
  sendJson(res, job->state == storage::JobState::Cancelled ? 200 : 202, jobJson(*job));
}

void retryJob(const httplib::Request& req, httplib::Response& res, ApiContext& ctx) {
  const Id id = idParam(req);
  switch (ctx.store.retryJob(id)) {
    case storage::JobChange::NotFound:
      fail(404, "job " + std::to_string(id) + " does not exist");
    case storage::JobChange::WrongState: {
      const auto job = ctx.store.job(id);
      fail(409, "job " + std::to_string(id) + " is " +
                    std::string(storage::jobStateName(job->state)) +
                    "; only failed or cancelled jobs can be retried");
    }
    case storage::JobChange::Done:
      break;
  }
  if (ctx.wake_workers) ctx.wake_workers();
  res.set_header("Location", jobLink(id));
  sendJson(res, 202, jobJson(*ctx.store.job(id)));
}

storage::TowerRow requireTower(ApiContext& ctx, const std::string& name) {
  auto tower = ctx.store.tower(name);
  if (!tower) fail(404, "tower \"" + name + "\" does not exist");
  return *tower;
}

std::string encodePathSegment(const std::string& text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '_' || c == '~') {
      out += c;
    } else {
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

std::string towerLink(const std::string& name) {
  return "/api/v1/towers/" + encodePathSegment(name);
}

void listSegments(const httplib::Request& req, httplib::Response& res, ApiContext& ctx) {
  const storage::TowerRow tower = requireTower(ctx, towerParam(req));
  json segments = json::array();
  for (const auto& segment : ctx.store.segments(tower.id)) {
    json scans = json::array();
    for (const auto& scan : ctx.store.scansOfSegment(segment.id)) {
      scans.push_back(scanSummary(ctx.store, scan));
    }
    segments.push_back({{"name", segment.name},
                        {"order", segment.order ? json(*segment.order) : json(nullptr)},
                        {"created_at", segment.created_at},
                        {"scans", scans}});
  }
  sendJson(res, 200, {{"tower", tower.name}, {"segments", segments}});
}

void listTowerChecks(const httplib::Request& req, httplib::Response& res, ApiContext& ctx) {
  const storage::TowerRow tower = requireTower(ctx, towerParam(req));
  json checks = json::array();
  for (const auto& check : ctx.store.checksOfTower(tower.id)) {
    json summary = {{"id", check.id},
                    {"state", check.state},
                    {"upper_scan", check.upper_scan},
                    {"lower_scan", check.lower_scan},
                    {"tolerance_mm", check.tolerance_mm},
                    {"automatic", check.automatic},
                    {"kind", check.automatic ? "automatic" : "manual"},
                    {"current", check.current},
                    {"segments", checkSegments(ctx.store, check)},
                    {"created_at", check.created_at},
                    {"links", {{"self", checkLink(check.id)}}}};
    if (check.report_json) {
      const json report = json::parse(*check.report_json);
      summary["max_error_mm"] = report.value("max_error_mm", 0.0);
      summary["within_tolerance"] = report.value("within_tolerance", false);
    }
    if (check.error) summary["error"] = *check.error;
    checks.push_back(summary);
  }
  sendJson(res, 200, {{"tower", tower.name}, {"assembly_checks", checks}});
}

std::map<std::pair<Method, std::string_view>, std::pair<Handler, ReaderHandler>> handlers(
    ApiContext& ctx) {
  auto& store = ctx.store;
  std::map<std::pair<Method, std::string_view>, std::pair<Handler, ReaderHandler>> h;
  h[{Method::Get, "/healthz"}].first = [](const auto&, auto& res) {
    sendJson(res, 200, {{"status", "ok"}});
  };
  h[{Method::Get, "/readyz"}].first = [&ctx](const auto&, auto& res) {
    if (!ctx.store.ping()) fail(503, "the database does not answer");
    const auto free_bytes = ctx.data.freeBytes();
    if (free_bytes < ctx.options.min_free_bytes) {
      fail(503, "only " + std::to_string(free_bytes) + " bytes free on the data disk");
    }
    sendJson(res, 200, {{"status", "ready"}, {"free_bytes", free_bytes}});
  };
  h[{Method::Get, "/"}].first = serveDashboard;
  h[{Method::Get, "/app.js"}].first = serveDashboard;
  h[{Method::Get, "/style.css"}].first = serveDashboard;
  h[{Method::Get, "/favicon.svg"}].first = serveDashboard;
  const ReaderHandler upload = [&ctx](const auto& req, auto& res, const auto& reader) {
    handleUpload(req, res, reader, ctx);
  };
  h[{Method::Post, "/api/v1/scans"}].second = upload;
  h[{Method::Put, "/api/v1/scans"}].second = upload;
  h[{Method::Get, "/api/v1/scans/{id}"}].first = [&store](const auto& req, auto& res) {
    const storage::ScanRow scan = requireScan(store, idParam(req));
    json doc = scanSummary(store, scan);
    doc["analysed"] = store.analysis(scan.id).has_value();
    sendJson(res, 200, doc);
  };
  h[{Method::Delete, "/api/v1/scans/{id}"}].first = [&ctx](const auto& req, auto& res) {
    deleteScan(req, res, ctx.store, ctx.data, ctx.log_error);
  };
  h[{Method::Get, "/api/v1/scans/{id}/analysis"}].first = [&store](const auto& req, auto& res) {
    const Id id = idParam(req);
    json doc = storedAnalysis(store, id);
    doc["scan_id"] = id;
    sendJson(res, 200, doc);
  };
  h[{Method::Get, "/api/v1/scans/{id}/faces/{face}/contour"}].first = [&store](const auto& req,
                                                                               auto& res) {
    const Id id = idParam(req);
    const std::string side = req.matches[2];
    const json analysis = storedAnalysis(store, id);
    if (analysis.at(side).is_null()) {
      fail(404, "scan " + std::to_string(id) + " has no " + side + " end face");
    }
    json doc = contourJson(faceFromJson(analysis.at(side)));
    doc["scan_id"] = id;
    sendJson(res, 200, doc);
  };
  h[{Method::Get, "/api/v1/jobs"}].first = [&ctx](const auto& req, auto& res) {
    listJobs(req, res, ctx);
  };
  h[{Method::Get, "/api/v1/jobs/{id}"}].first = [&store](const auto& req, auto& res) {
    const Id id = idParam(req);
    const auto job = store.job(id);
    if (!job) fail(404, "job " + std::to_string(id) + " does not exist");
    sendJson(res, 200, jobJson(*job));
  };
  h[{Method::Delete, "/api/v1/jobs/{id}"}].first = [&ctx](const auto& req, auto& res) {
    cancelJob(req, res, ctx);
  };
  h[{Method::Post, "/api/v1/jobs/{id}/retry"}].second = [&ctx](const auto& req, auto& res,
                                                               const auto& reader) {
    reader([](const char*, std::size_t) { return true; });  // any body is ignored
    retryJob(req, res, ctx);
  };
  h[{Method::Get, "/api/v1/towers"}].first = [&ctx](const auto&, auto& res) {
    json towers = json::array();
    for (const auto& t : ctx.store.towers()) {
      json tower = {{"name", t.name},
                    {"segments", t.segments},
                    {"created_at", t.created_at},
                    {"links",
                     {{"segments", towerLink(t.name) + "/segments"},
                      {"assembly_checks", towerLink(t.name) + "/assembly-checks"}}}};
      tower.update(towerToleranceJson(t, ctx));
      towers.push_back(std::move(tower));
    }
    sendJson(res, 200, {{"towers", towers}});
  };
  h[{Method::Put, "/api/v1/towers/{tower}"}].second =
      [&ctx](const auto& req, auto& res, const auto& reader) { putTower(req, res, reader, ctx); };
  h[{Method::Get, "/api/v1/towers/{tower}/segments"}].first = [&ctx](const auto& req, auto& res) {
    listSegments(req, res, ctx);
  };
  h[{Method::Get, "/api/v1/towers/{tower}/assembly-checks"}].first =
      [&ctx](const auto& req, auto& res) { listTowerChecks(req, res, ctx); };
  h[{Method::Post, "/api/v1/assembly-checks"}].second = [&ctx](const auto& req, auto& res,
                                                               const auto& reader) {
    createCheck(req, res, reader, ctx);
  };
  h[{Method::Get, "/api/v1/assembly-checks/{id}"}].first = [&store](const auto& req, auto& res) {
    const Id id = idParam(req);
    const auto check = store.check(id);
    if (!check) fail(404, "assembly check " + std::to_string(id) + " does not exist");
    sendJson(res, 200, checkJson(store, *check));
  };
  h[{Method::Get, "/metrics"}].first = [&ctx](const auto& req, auto& res) {
    serveMetrics(req, res, ctx);
  };
  h[{Method::Get, "/api/v1/assembly-checks/{id}/plot.svg"}].first =
      [&store](const auto& req, auto& res) { checkPlot(req, res, store); };
  h[{Method::Get, "/api/v1/scans/{id}/faces/{face}/plot.svg"}].first =
      [&store](const auto& req, auto& res) { facePlot(req, res, store); };
  return h;
}

// The one place a failure becomes a problem document.
void answerFailure(httplib::Response& res, const std::exception& error, ApiContext& ctx) {
  const Problem problem = problemFrom(error);
  const std::string line = "request " + t_request.id + ": " + error.what();
  // Busy (503) and a full disk (507) are the site's conditions, not server faults.
  if (problem.status == 503 || problem.status == 507) {
    if (ctx.log_warning) ctx.log_warning(line);
  } else if (problem.status >= 500 && ctx.log_error) {
    ctx.log_error(line);
  }
  // A cut-off upload's rest is not read: the connection ends with the answer.
  sendProblem(res, problem);
  if (problem.status == 408) closeAfterAnswer(res);
}

Handler guarded(Handler handler, ApiContext& ctx) {
  return [handler = std::move(handler), &ctx](const httplib::Request& req, httplib::Response& res) {
    try {
      handler(req, res);
    } catch (const std::exception& e) {
      answerFailure(res, e, ctx);
    }
  };
}

std::string authProblem(const httplib::Request& req, const ApiContext& ctx);

httplib::Server::HandlerWithContentReader guarded(ReaderHandler handler, ApiContext& ctx) {
  return [handler = std::move(handler), &ctx](const httplib::Request& req, httplib::Response& res,
                                              const httplib::ContentReader& reader) {
    bool consumed = false;
    bool read_all = false;  // the body was read to its end
    const httplib::ContentReader tracked(
        [&](httplib::ContentReceiver receiver) {
          consumed = true;
          read_all = reader(std::move(receiver));
          return read_all;
        },
        [&](httplib::MultipartContentHeader header, httplib::ContentReceiver receiver) {
          consumed = true;
          read_all = reader(std::move(header), std::move(receiver));
          return read_all;
        });
    try {
      // Requests with a body are authenticated here rather than before routing, so that a
      // refusal can still drain the body.
      if (const std::string detail = authProblem(req, ctx); !detail.empty()) {
        res.set_header("WWW-Authenticate", "Bearer");
        throw ApiError(401, detail);
      }
      handler(req, res, tracked);
    } catch (const std::exception& e) {
      const bool drained = consumed ? read_all : drainBody(req, reader);
      answerFailure(res, e, ctx);
      // The unread rest of the body must not be read as the next request.
      if (!drained) closeAfterAnswer(res);
    }
  };
}

bool isPublic(const std::string& path) {
  return path == "/healthz" || path == "/readyz" || dashboardAsset(path) != nullptr;
}

// Empty when the request may pass; otherwise the 401 detail.
std::string authProblem(const httplib::Request& req, const ApiContext& ctx) {
  if (ctx.options.token.empty() || isPublic(req.path)) return {};
  // Whole: httplib's get_header_value would end "Bearer secret\0garbage" at the NUL.
  const std::string header = wholeHeader(req, "Authorization");
  constexpr std::string_view scheme = "bearer ";
  if (header.empty()) return "an Authorization: Bearer token is required";
  // The scheme is case-insensitive (RFC 9110 11.1).
  const auto same = [](char expected, char got) {
    return std::tolower(static_cast<unsigned char>(got)) == static_cast<unsigned char>(expected);
  };
  if (header.size() <= scheme.size() ||
      !std::equal(scheme.begin(), scheme.end(), header.begin(), same)) {
    return "the Authorization header must be \"Bearer <token>\"";
  }
  if (!tokenMatches(std::string_view(header).substr(scheme.size()), ctx.options.token)) {
    return "the token is not valid";
  }
  return {};
}

// Empty when the body's framing is sound. httplib reads Content-Length "1e3" as 1 and
// takes the first of two differing lengths; either would leave bytes of the body to be
// read as another request.
std::string framingProblem(const httplib::Request& req) {
  if (req.get_header_value_count("Authorization") > 1) {
    return "the request has more than one Authorization header";
  }
  const std::size_t lengths = req.get_header_value_count("Content-Length");
  if (lengths == 0) return {};
  if (req.has_header("Transfer-Encoding")) {
    return "a request must not have both Content-Length and Transfer-Encoding";
  }
  const std::string first = req.get_header_value("Content-Length");
  for (std::size_t i = 0; i < lengths; ++i) {
    const std::string value = req.get_header_value("Content-Length", i);
    if (value != first) return "the request has differing Content-Length headers";
    if (value.empty() || value.find_first_not_of("0123456789") != std::string::npos) {
      return "Content-Length must be a decimal number of bytes";
    }
  }
  return {};
}

void answerUnauthorized(httplib::Response& res, const std::string& detail) {
  res.set_header("WWW-Authenticate", "Bearer");
  sendProblem(res, makeProblem(401, detail));
}

struct CompiledRoute {
  Route route;
  std::regex pattern;
};

const std::vector<CompiledRoute>& compiledRoutes() {
  static const std::vector<CompiledRoute> table = [] {
    std::vector<CompiledRoute> out;
    for (const Route& route : routes())
      out.push_back({route, std::regex(routePattern(route.path))});
    return out;
  }();
  return table;
}

// The methods that serve this path ("" for none), for 404, 405 and Allow.
std::string allowedMethods(const std::string& path) {
  std::string allow;
  for (const auto& [route, pattern] : compiledRoutes()) {
    if (std::regex_match(path, pattern)) {
      if (!allow.empty()) allow += ", ";
      allow += methodName(route.method);
    }
  }
  return allow;
}

bool hasRoute(const std::string& method, const std::string& path) {
  for (const auto& [route, pattern] : compiledRoutes()) {
    if (methodName(route.method) == method && std::regex_match(path, pattern)) return true;
  }
  return false;
}

}  // namespace

bool tokenMatches(std::string_view presented, std::string_view expected) {
  // Compare digests, so neither the length nor the first differing byte shows in timing.
  storage::Sha256 a;
  a.update(presented);
  storage::Sha256 b;
  b.update(expected);
  const std::string x = a.hexDigest();
  const std::string y = b.hexDigest();
  unsigned char diff = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    diff = static_cast<unsigned char>(diff | (x[i] ^ y[i]));
  }
  return diff == 0;
}

void mountApi(httplib::Server& server, ApiContext& ctx) {
  auto table = handlers(ctx);
  for (const Route& route : routes()) {
    const auto it = table.find({route.method, route.path});
    if (it == table.end() || (!it->second.first && !it->second.second)) {
      throw std::logic_error("no handler for " + std::string(methodName(route.method)) + " " +
                             std::string(route.path));
    }
    const std::string pattern = routePattern(route.path);
    auto& [plain, with_reader] = it->second;
    switch (route.method) {
      case Method::Get:
        server.Get(pattern, guarded(plain, ctx));
        break;
      case Method::Delete:
        server.Delete(pattern, guarded(plain, ctx));
        break;
      case Method::Post:
        server.Post(pattern, guarded(with_reader, ctx));
        break;
      case Method::Put:
        server.Put(pattern, guarded(with_reader, ctx));
        break;
    }
    table.erase(it);
  }
  if (!table.empty()) throw std::logic_error("a handler has no route in routes()");

  server.set_payload_max_length(static_cast<std::size_t>(ctx.options.max_upload_bytes));

  server.set_pre_routing_handler([&ctx](const httplib::Request& req, httplib::Response& res) {
    beginRequest(res);
    // httplib bounds each header line (8 KiB) but not their number.
    constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
    std::size_t header_bytes = 0;
    for (const auto& [name, value] : req.headers) header_bytes += name.size() + value.size() + 4;
    if (header_bytes > kMaxHeaderBytes) {
      sendProblem(res,
                  makeProblem(431, "the request headers are " + std::to_string(header_bytes) +
                                       " bytes; the limit is " + std::to_string(kMaxHeaderBytes)));
      closeAfterAnswer(res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (const std::string problem = transferCodingProblem(req); !problem.empty()) {
      sendProblem(res, makeProblem(501, problem));
      closeAfterAnswer(res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (const std::string problem = framingProblem(req); !problem.empty()) {
      sendProblem(res, makeProblem(400, problem));
      closeAfterAnswer(res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (ctx.options.token.empty()) {
      std::string problem = loopbackHostProblem(req, ctx.options.port);
      if (problem.empty()) problem = crossOriginProblem(req);
      if (!problem.empty()) {
        // The refused body is not read: the connection ends with this answer.
        sendProblem(res, makeProblem(403, problem));
        closeAfterAnswer(res);
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    const bool has_body = req.has_header("Transfer-Encoding") ||
                          req.get_header_value<std::uint64_t>("Content-Length") > 0;
    // A request with a body is authenticated by its handler, which can drain the body.
    const bool body_route = req.method == "POST" || req.method == "PUT";
    if (!(has_body && body_route && hasRoute(req.method, req.path))) {
      if (const std::string detail = authProblem(req, ctx); !detail.empty()) {
        answerUnauthorized(res, detail);
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    // Unknown paths and methods are answered before httplib would read a body.
    if (!hasRoute(req.method, req.path)) {
      const std::string allow = allowedMethods(req.path);
      if (allow.empty()) {
        sendProblem(res, makeProblem(404, "no such resource: " + req.path));
      } else {
        res.set_header("Allow", allow);
        sendProblem(res, makeProblem(405, req.method + " is not allowed on " + req.path +
                                              "; allowed: " + allow));
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    // httplib reads a POST without Content-Length until the connection closes: refuse it,
    // except for the body-less retry, which is answered here.
    const bool has_body_framing =
        req.has_header("Content-Length") || req.has_header("Transfer-Encoding");
    if ((req.method == "POST" || req.method == "PUT") && !has_body_framing) {
      static const std::regex retry(routePattern("/api/v1/jobs/{id}/retry"));
      std::smatch match;
      if (std::regex_match(req.path, match, retry)) {
        httplib::Request copy = req;
        copy.matches = match;
        try {
          retryJob(copy, res, ctx);
        } catch (const std::exception& e) {
          answerFailure(res, e, ctx);
        }
      } else {
        sendProblem(res, makeProblem(411,
                                     "a Content-Length header (or chunked encoding) is "
                                     "required"));
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  server.set_exception_handler(
      [&ctx](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        beginRequest(res);
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          answerFailure(res, e, ctx);
        } catch (...) {
          sendProblem(res, makeProblem(500, "internal error; see the server log"));
        }
      });

  server.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
        beginRequest(res);
        if (res.get_header_value("Content-Type") == kProblemContentType) {
          return httplib::Server::HandlerResponse::Unhandled;
        }
        std::string detail;
        Problem problem;
        if (res.status == 404) {
          problem = makeProblem(404, "no such resource: " + req.path);
        } else if (res.status == 413) {
          problem = makeProblem(413, "the body is larger than the limit");
        } else if (res.status == 400) {
          // What follows a request httplib could not parse cannot be trusted as a request.
          problem = makeProblem(400, "malformed request (request line, headers or body)");
        } else {
          problem = makeProblem(res.status, "the request could not be served");
        }
        sendProblem(res, problem);
        // What follows a request httplib could not parse cannot be trusted as a request.
        if (res.status == 400 || res.status == 414) closeAfterAnswer(res);
        return httplib::Server::HandlerResponse::Handled;
      }));

  server.set_logger([&ctx](const httplib::Request& req, const httplib::Response& res) {
    if (ctx.metrics) {
      const auto seconds = t_request.active
                               ? std::chrono::duration<double>(Clock::now() - t_request.start)
                               : std::chrono::duration<double>::zero();
      ctx.metrics->countRequest(req.method, req.path, res.status, seconds.count());
      ctx.metrics->countUploadBytes(t_request.bytes_in);
    }
    if (ctx.log_request) {
      RequestLog entry;
      entry.id = res.get_header_value("X-Request-Id");
      entry.method = req.method;
      entry.path = req.path;
      entry.status = res.status;
      entry.bytes_in = t_request.bytes_in;
      // A closing answer (closeAfterAnswer) has its body in a provider.
      entry.bytes_out = res.body.empty() ? res.content_length_ : res.body.size();
      entry.ms =
          t_request.active
              ? std::chrono::duration<double, std::milli>(Clock::now() - t_request.start).count()
              : 0.0;
      entry.remote = req.remote_addr;
      ctx.log_request(entry);
    }
    t_request.active = false;
  });
}

}  // namespace towerscan::api
