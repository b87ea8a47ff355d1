#include "api/TusRoutes.h"

#include "api/Checks.h"
#include "api/HttpSupport.h"
#include "api/Middleware.h"
#include "api/UploadReceiver.h"
#include "api/UploadReplay.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <map>

namespace towerscan::api {
namespace {

using nlohmann::json;
using storage::ResumableInfo;
using storage::ResumableUploads;

constexpr const char* kVersion = "1.0.0";
constexpr const char* kUploadsPath = "/api/v1/uploads";
constexpr const char* kOctetStream = "application/offset+octet-stream";
/// Committed (fsynced and recorded) at least this often within one PATCH, so that a
/// crash of the server keeps most of a long PATCH.
constexpr std::uint64_t kCommitBytes = std::uint64_t{64} << 20;

// --- Header values -----------------------------------------------------------------------

// Strict base64 (RFC 4648 section 4, padded); nullopt for anything else.
std::optional<std::string> base64Decode(std::string_view text) {
  static constexpr std::string_view kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  if (text.size() % 4 != 0) return std::nullopt;
  std::string out;
  std::uint32_t bits = 0;
  int count = 0;
  std::size_t padding = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '=') {
      if (i + 2 < text.size() || ++padding > 2) return std::nullopt;
      bits <<= 6;
    } else {
      const std::size_t value = kAlphabet.find(text[i]);
      if (value == std::string_view::npos || padding > 0) return std::nullopt;
      bits = (bits << 6) | static_cast<std::uint32_t>(value);
    }
    if (++count == 4) {
      const std::array bytes = {static_cast<char>(bits >> 16), static_cast<char>(bits >> 8),
                                static_cast<char>(bits)};
      out.append(bytes.data(), 3 - padding);
      bits = 0;
      count = 0;
    }
  }
  return out;
}

// A non-negative decimal header (Upload-Length, Upload-Offset); 400 when absent or malformed.
std::uint64_t byteCount(const httplib::Request& req, const char* name) {
  if (!req.has_header(name)) fail(400, std::string(name) + " is required");
  const std::string text = req.get_header_value(name);
  if (text.empty() || text.size() > 19 || text.find_first_not_of("0123456789") != text.npos) {
    fail(400, std::string(name) + " must be a decimal number of bytes, not \"" + text + "\"");
  }
  return std::stoull(text);
}

// The metadata keys: PUT /scans's query parameters, and the file's name.
constexpr std::array<std::string_view, 8> kMetadataKeys = {
    "tower", "segment", "units", "order", "format", "register", "design_x", "filename"};

// Upload-Metadata ("key base64,key base64"), decoded; 400 naming what is wrong.
std::map<std::string, std::string> parseMetadata(const std::string& header) {
  std::map<std::string, std::string> pairs;
  std::string_view rest = header;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    std::string_view pair = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
    while (!pair.empty() && pair.back() == ' ') pair.remove_suffix(1);
    const std::size_t space = pair.find(' ');
    const std::string key(pair.substr(0, space));
    const std::string_view encoded =
        space == std::string_view::npos ? std::string_view() : pair.substr(space + 1);
    if (std::find(kMetadataKeys.begin(), kMetadataKeys.end(), key) == kMetadataKeys.end()) {
      fail(400,
           "Upload-Metadata key \"" + key.substr(0, 64) +
               "\" is not one of tower, segment, units, order, format, register, design_x, "
               "filename",
           "unknown-parameter");
    }
    const std::optional<std::string> value = base64Decode(encoded);
    if (!value) fail(400, "Upload-Metadata value of \"" + key + "\" is not base64");
    if (!pairs.emplace(key, *value).second) {
      fail(400, "Upload-Metadata key \"" + key + "\" is given more than once");
    }
  }
  return pairs;
}

// The upload's parameters from its metadata, checked as PUT /scans checks its query (and
// the client's Idempotency-Key as PUT checks the header).
UploadRequest uploadRequest(const std::string& metadata,
                            const std::optional<std::string>& client_key) {
  httplib::Request as_query;
  std::optional<std::string> filename;
  for (auto& [key, value] : parseMetadata(metadata)) {
    if (key == "filename") {
      filename = value.substr(0, 255);
    } else {
      as_query.params.emplace(key, value);
    }
  }
  if (client_key) as_query.set_header("Idempotency-Key", *client_key);
  UploadRequest up = uploadParameters(as_query);
  if (filename) {
    up.scan.original_name = filename;
    if (!up.declared) up.declared = engine::formatFromExtension(*filename);
  }
  return up;
}

// A record's time in UTC, by strftime `format`.
std::string utc(std::int64_t unix_s, const char* format) {
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[64];
  std::strftime(text, sizeof text, format, &tm);
  return text;
}

// RFC 9110's IMF-fixdate (Upload-Expires).
std::string httpDate(std::int64_t unix_s) {
  return utc(unix_s, "%a, %d %b %Y %H:%M:%S GMT");
}

std::string uploadLink(const std::string& id) {
  return std::string(kUploadsPath) + "/" + id;
}

// --- Lookups -----------------------------------------------------------------------------

ResumableUploads& requireUploads(ApiContext& ctx) {
  if (ctx.resumable == nullptr) fail(404, "resumable uploads are not enabled on this server");
  return *ctx.resumable;
}

// 412 unless the request speaks tus 1.0.0.
void requireVersion(const httplib::Request& req, httplib::Response& res) {
  const std::string version = req.get_header_value("Tus-Resumable");
  if (version == kVersion) return;
  res.set_header("Tus-Version", kVersion);
  fail(412,
       version.empty()
           ? std::string("a Tus-Resumable: 1.0.0 header is required")
           : "Tus-Resumable " + version.substr(0, 32) + " is not supported (only 1.0.0)",
       "tus-version");
}

std::string uploadId(const httplib::Request& req) {
  return req.matches[1];
}

// The upload's record; 404 when there is none or it has expired (then it is removed), 410
// when its file was refused as a scan.
ResumableInfo requireUpload(ResumableUploads& uploads, const std::string& id) {
  std::optional<ResumableInfo> info = uploads.find(id);
  if (info && info->expires_s <= storage::unixSeconds()) {
    uploads.sweep();
    info = uploads.find(id);  // still there while another request holds it
  }
  if (!info) fail(404, "no upload " + id.substr(0, 64) + " (never created, expired or deleted)");
  if (info->refused_status != 0) {
    fail(410,
         "upload " + id + " was received whole but refused as a scan (" +
             std::to_string(info->refused_status) + "): " + info->refused_detail,
         "upload-refused");
  }
  return *info;
}

ResumableUploads::Lease requireLease(ResumableUploads& uploads, const std::string& id) {
  std::optional<ResumableUploads::Lease> lease = [&] {
    try {
      return uploads.acquire(id);
    } catch (const std::out_of_range&) {
      fail(404, "no upload " + id + " (expired or deleted)");
    }
  }();
  if (!lease) {
    fail(423, "another request is writing upload " + id + "; retry shortly", "upload-locked");
  }
  return std::move(*lease);
}

// --- Completion --------------------------------------------------------------------------

// The whole file received: it becomes a scan as PUT /scans makes one, once. A refusal (the
// file is no scan, the key names another) is recorded, so that it is answered again.
void settle(ApiContext& ctx, ResumableUploads::Lease& lease) {
  const ResumableInfo& info = lease.info();
  const std::filesystem::path part = ctx.resumable->partPath(info.id);
  if (!std::filesystem::exists(part)) {
    // Stored as a scan before a crash lost the record's last update.
    const auto first = ctx.store.scanForKey(info.idempotency_key);
    if (!first) fail(500, "upload " + info.id + " lost its file");
    lease.stored(first->scan_id, first->job_id, false);
    return;
  }
  UploadRequest up = uploadRequest(
      info.metadata, info.client_key ? std::optional(info.idempotency_key) : std::nullopt);
  // Without a key of its own the upload has one, so that its scan is found again after a crash.
  up.scan.idempotency_key = info.idempotency_key;
  storage::UploadFile file(ctx.data.adopt(part), info.length, lease.sha256());
  httplib::Response answer;
  try {
    storeScanFile(answer, ctx, up, file);
  } catch (const ApiError& e) {
    lease.refused(e.status(), e.what());
    throw;
  } catch (...) {
    // A fault, not the file's: keep the bytes where they were for a retry.
    if (file.path() != part) file.moveTo(part);
    file.keep();
    throw;
  }
  const json doc = json::parse(answer.body);
  lease.stored(doc.at("scan_id").get<std::int64_t>(), doc.at("job_id").get<std::int64_t>(),
               answer.has_header("Idempotent-Replay"));
}

// Settles a whole but unsettled upload (a completion that failed, or a crash before it).
ResumableInfo settled(ApiContext& ctx, const ResumableInfo& info) {
  if (info.finished() || info.offset < info.length) return info;
  ResumableUploads::Lease lease = requireLease(*ctx.resumable, info.id);
  if (!lease.info().finished()) settle(ctx, lease);
  return lease.info();
}

// The headers every answer about an upload carries.
void describe(httplib::Response& res, const ResumableInfo& info) {
  res.set_header("Upload-Offset", std::to_string(info.offset));
  res.set_header("Upload-Expires", httpDate(info.expires_s));
  res.set_header("Cache-Control", "no-store");
  if (info.scan_id == 0) return;
  // Appended: GCC 12 flags "<" + string with -Wrestrict.
  std::string link(1, '<');
  link += scanLink(info.scan_id);
  link += ">; rel=\"scan\", <";
  link += jobLink(info.job_id);
  link += ">; rel=\"job\"";
  res.set_header("Link", link);
  if (info.replayed) res.set_header("Idempotent-Replay", "true");
}

// --- PATCH body --------------------------------------------------------------------------

// Upload-Checksum: "<algorithm> <base64 digest>"; 400 for an algorithm not offered.
struct Checksum {
  std::string algorithm;
  std::string digest;
};

std::optional<Checksum> requestChecksum(const httplib::Request& req) {
  if (!req.has_header("Upload-Checksum")) return std::nullopt;
  const std::string value = req.get_header_value("Upload-Checksum");
  const std::size_t space = value.find(' ');
  Checksum checksum{value.substr(0, space), ""};
  if (checksum.algorithm != "sha1" && checksum.algorithm != "sha256") {
    fail(400, "Upload-Checksum algorithm \"" + checksum.algorithm.substr(0, 32) +
                  "\" is not supported (sha1, sha256)");
  }
  const std::optional<std::string> digest =
      space == std::string::npos ? std::nullopt : base64Decode(value.substr(space + 1));
  const std::size_t size = checksum.algorithm == "sha1" ? 20 : 32;
  if (!digest || digest->size() != size) {
    fail(400, "Upload-Checksum must be \"" + checksum.algorithm + " <base64 of the " +
                  std::to_string(size) + "-byte digest>\"");
  }
  checksum.digest = *digest;
  return checksum;
}

// Streams a PATCH body into the lease within the upload's length and the rate limit.
// Returns whether the body was read whole; a refusal is kept in `failure`.
class PatchStream {
 public:
  PatchStream(const ApiContext& ctx, ResumableUploads::Lease& lease, storage::ChunkDigest* digest)
      : ctx_(ctx), lease_(lease), digest_(digest) {}

  bool receive(const char* data, std::size_t size) {
    try {
      const ResumableInfo& info = lease_.info();
      if (info.offset + lease_.pending() + size > info.length) {
        fail(413, "the body goes past Upload-Length (" + std::to_string(info.length) + " bytes)");
      }
      if (ctx_.stopping) fail(503, "the server is stopping; resume the upload when it is back");
      checkUploadRate(ctx_.options, total_, started_);
      lease_.write(data, size);
      total_ += size;
      if (digest_ != nullptr) {
        digest_->update(data, size);
      } else if (lease_.pending() >= kCommitBytes) {
        lease_.commit();
      }
      return true;
    } catch (const ApiError& e) {
      failure = e;
    } catch (const storage::FileError& e) {
      failure = e.noSpace() ? ApiError(507, "the disk is full; the upload keeps what it held")
                            : ApiError(500, "cannot write the upload file");
    }
    return false;
  }

  [[nodiscard]] std::uint64_t total() const { return total_; }
  std::optional<ApiError> failure;

 private:
  const ApiContext& ctx_;
  ResumableUploads::Lease& lease_;
  storage::ChunkDigest* digest_;
  const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::uint64_t total_ = 0;
};

bool isOctetStream(const std::string& content_type) {
  std::string type = content_type.substr(0, content_type.find(';'));
  while (!type.empty() && type.back() == ' ') type.pop_back();
  for (char& c : type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return type == kOctetStream;
}

}  // namespace

void tusOptions(const httplib::Request&, httplib::Response& res, const httplib::ContentReader&,
                ApiContext& ctx) {
  requireUploads(ctx);
  res.status = 204;
  res.set_header("Tus-Version", kVersion);
  res.set_header("Tus-Extension", "creation,expiration,termination,checksum");
  res.set_header("Tus-Max-Size", std::to_string(ctx.options.max_upload_bytes));
  res.set_header("Tus-Checksum-Algorithm", "sha1,sha256");
}

void tusCreate(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
               ApiContext& ctx) {
  ResumableUploads& uploads = requireUploads(ctx);
  requireVersion(req, res);
  if (req.has_header("Upload-Defer-Length")) {
    fail(400, "Upload-Defer-Length is not supported: give Upload-Length");
  }
  if (req.has_header("Transfer-Encoding") ||
      req.get_header_value<std::uint64_t>("Content-Length")) {
    fail(400, "the creation request takes no body: send the bytes by PATCH");
  }
  const std::uint64_t length = byteCount(req, "Upload-Length");
  if (length == 0) fail(400, "Upload-Length is 0: an empty file is no scan");
  if (length > ctx.options.max_upload_bytes) {
    fail(413, "Upload-Length is " + std::to_string(length) +
                  " bytes; the limit (Tus-Max-Size) is " +
                  std::to_string(ctx.options.max_upload_bytes));
  }
  const std::string metadata = req.get_header_value("Upload-Metadata");
  const std::optional<std::string> client_key =
      req.has_header("Idempotency-Key") ? std::optional(req.get_header_value("Idempotency-Key"))
                                        : std::nullopt;
  // Checked now, so that a bad upload is refused before a byte is sent.
  const UploadRequest up = uploadRequest(metadata, client_key);
  uploads.sweep();
  if (client_key) {
    const std::string& key = *client_key;
    if (const auto live = uploads.findByKey(key)) {
      if (live->metadata != metadata || live->length != length) {
        refuseKeyReuse(key, "Upload-Metadata or Upload-Length");
      }
      res.status = 201;
      res.set_header("Location", uploadLink(live->id));
      res.set_header("Upload-Expires", httpDate(live->expires_s));
      res.set_header("Idempotent-Replay", "true");
      return;
    }
    if (const auto first = ctx.store.scanForKey(key)) {
      const storage::ScanRow row = requireScan(ctx.store, first->scan_id);
      if (const std::string differs = keyReuseProblem(up.scan, up.declared, row); !differs.empty())
        refuseKeyReuse(key, differs);
    }
  }
  const std::uint64_t reserved = uploads.reservedBytes();
  if (reserved + length > ctx.options.max_resumable_bytes) {
    fail(507,
         "unfinished resumable uploads hold " + std::to_string(reserved) + " of " +
             std::to_string(ctx.options.max_resumable_bytes) + " bytes; finish or delete one",
         "uploads-limit");
  }
  if (length + ctx.options.min_free_bytes > ctx.data.freeBytes()) {
    fail(507, "not enough free disk space for a " + std::to_string(length) + "-byte upload");
  }
  const ResumableInfo info = uploads.create(length, metadata, client_key);
  res.status = 201;
  res.set_header("Location", uploadLink(info.id));
  res.set_header("Upload-Expires", httpDate(info.expires_s));
}

void tusStatus(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&,
               ApiContext& ctx) {
  ResumableUploads& uploads = requireUploads(ctx);
  if (req.method == "HEAD") requireVersion(req, res);
  const ResumableInfo info = settled(ctx, requireUpload(uploads, uploadId(req)));
  res.set_header("Upload-Length", std::to_string(info.length));
  if (!info.metadata.empty()) res.set_header("Upload-Metadata", info.metadata);
  describe(res, info);
  json doc = {{"id", info.id},
              {"offset", info.offset},
              {"length", info.length},
              {"created_at", utc(info.created_s, "%Y-%m-%dT%H:%M:%SZ")},
              {"expires_at", utc(info.expires_s, "%Y-%m-%dT%H:%M:%SZ")},
              {"state", info.scan_id != 0 ? "stored" : "receiving"}};
  json metadata = json::object();
  for (const auto& [key, value] : parseMetadata(info.metadata)) metadata[key] = value;
  doc["metadata"] = std::move(metadata);
  if (info.scan_id != 0) {
    if (const auto scan = ctx.store.scan(info.scan_id)) {
      doc["scan"] = acceptedDocument(
          {storage::ScanCreation::Outcome::Created, info.scan_id, info.job_id}, *scan);
    }
  }
  sendJson(res, 200, doc);
}

void tusPatch(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& reader, ApiContext& ctx) {
  ResumableUploads& uploads = requireUploads(ctx);
  requireVersion(req, res);
  if (!isOctetStream(req.get_header_value("Content-Type"))) {
    fail(415, "a PATCH body must be sent as Content-Type: application/offset+octet-stream");
  }
  const std::uint64_t offset = byteCount(req, "Upload-Offset");
  const std::optional<Checksum> checksum = requestChecksum(req);
  const std::string id = uploadId(req);
  const ResumableInfo known = requireUpload(uploads, id);
  if (offset != known.offset) {
    res.set_header("Upload-Offset", std::to_string(known.offset));
    fail(409,
         "Upload-Offset is " + std::to_string(offset) + " but upload " + id + " holds " +
             std::to_string(known.offset) + " bytes: resume at " + std::to_string(known.offset),
         "upload-offset-mismatch");
  }
  const std::uint64_t announced = req.get_header_value<std::uint64_t>("Content-Length");
  if (offset + announced > known.length) {
    fail(413, "the body's " + std::to_string(announced) + " bytes go past Upload-Length (" +
                  std::to_string(known.length - offset) + " left)");
  }
  if (announced + ctx.options.min_free_bytes > ctx.data.freeBytes()) {
    fail(507, "not enough free disk space for " + std::to_string(announced) + " more bytes");
  }
  const UploadSlot slot(res, ctx);
  ResumableUploads::Lease lease = requireLease(uploads, id);
  if (lease.info().offset != offset)
    fail(409, "the upload moved on; HEAD it", "upload-offset-mismatch");
  if (lease.info().finished()) {
    describe(res, lease.info());
    res.status = 204;
    return;
  }
  std::optional<storage::ChunkDigest> digest;
  if (checksum) digest.emplace(checksum->algorithm);
  lease.open();
  PatchStream stream(ctx, lease, digest ? &*digest : nullptr);
  const bool complete =
      reader([&](const char* data, std::size_t size) { return stream.receive(data, size); });
  countBytesIn(stream.total());
  if (checksum) {
    // A chunk is kept only whole and verified.
    if (!complete || stream.failure) {
      lease.discard();
    } else if (digest->finish() != checksum->digest) {
      lease.discard();
      fail(460,
           "the chunk's " + checksum->algorithm +
               " does not match Upload-Checksum; it was discarded: resend it from offset " +
               std::to_string(offset),
           "checksum-mismatch");
    }
  }
  // Whatever arrived whole is kept, even of a body cut short: the client resumes after it.
  lease.commit();
  if (stream.failure) throw *stream.failure;
  if (!complete) {
    fail(400, "the body was interrupted after " + std::to_string(stream.total()) +
                  " bytes; the upload holds " + std::to_string(lease.info().offset));
  }
  if (lease.info().offset == lease.info().length) {
    settle(ctx, lease);
  } else {
    (void)lease.sha256();  // hash what arrived while it is in the page cache
  }
  describe(res, lease.info());
  res.status = 204;
}

void tusTerminate(const httplib::Request& req, httplib::Response& res,
                  const httplib::ContentReader&, ApiContext& ctx) {
  ResumableUploads& uploads = requireUploads(ctx);
  requireVersion(req, res);
  const std::string id = uploadId(req);
  if (!uploads.find(id)) fail(404, "no upload " + id.substr(0, 64) + " (expired or deleted)");
  if (!uploads.remove(id)) {
    fail(423, "another request is writing upload " + id + "; retry shortly", "upload-locked");
  }
  res.status = 204;
}

void addTusHeaders(const httplib::Request& req, httplib::Response& res) {
  if (req.path.rfind(kUploadsPath, 0) == 0 && !res.has_header("Tus-Resumable")) {
    res.set_header("Tus-Resumable", kVersion);
  }
}

}  // namespace towerscan::api
