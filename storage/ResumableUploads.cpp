#include "storage/ResumableUploads.h"

#include "storage/PosixFiles.h"
#include "storage/ScanFiles.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace towerscan::storage {
namespace {

constexpr std::size_t kBufferBytes = 1 << 20;

bool isId(const std::string& id) {
  return id.size() == 32 && id.find_first_not_of("0123456789abcdef") == std::string::npos;
}

void writeAll(int fd, const char* p, std::size_t left, const char* what) {
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throwErrno(what);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

// One line per field; no value holds a newline (headers cannot, details are flattened).
std::string serialise(const ResumableInfo& info) {
  std::string detail = info.refused_detail;
  for (char& c : detail)
    if (c == '\n' || c == '\r') c = ' ';
  std::ostringstream out;
  out << "length=" << info.length << "\noffset=" << info.offset << "\ncreated=" << info.created_s
      << "\nexpires=" << info.expires_s << "\nmetadata=" << info.metadata
      << "\nkey=" << info.idempotency_key << "\nclient_key=" << (info.client_key ? 1 : 0)
      << "\nscan=" << info.scan_id << "\njob=" << info.job_id
      << "\nreplayed=" << (info.replayed ? 1 : 0) << "\nrefused_status=" << info.refused_status
      << "\nrefused_detail=" << detail << "\n";
  return out.str();
}

std::optional<ResumableInfo> parse(const std::string& id, const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::map<std::string, std::string> fields;
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq != std::string::npos) fields[line.substr(0, eq)] = line.substr(eq + 1);
  }
  ResumableInfo info;
  info.id = id;
  try {
    info.length = std::stoull(fields.at("length"));
    info.offset = std::stoull(fields.at("offset"));
    info.created_s = std::stoll(fields.at("created"));
    info.expires_s = std::stoll(fields.at("expires"));
    info.metadata = fields.at("metadata");
    info.idempotency_key = fields.at("key");
    info.client_key = fields.at("client_key") == "1";
    info.scan_id = std::stoll(fields.at("scan"));
    info.job_id = std::stoll(fields.at("job"));
    info.replayed = fields.at("replayed") == "1";
    info.refused_status = std::stoi(fields.at("refused_status"));
    info.refused_detail = fields.at("refused_detail");
  } catch (const std::exception&) {
    return std::nullopt;  // torn or foreign: never written so by saveInfo's rename
  }
  if (info.offset > info.length) return std::nullopt;
  return info;
}

}  // namespace

std::int64_t unixSeconds() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// --- ChunkDigest -------------------------------------------------------------------------

struct ChunkDigest::State {
  EVP_MD_CTX* context = EVP_MD_CTX_new();
  ~State() { EVP_MD_CTX_free(context); }
};

ChunkDigest::ChunkDigest(const std::string& algorithm) : state_(std::make_unique<State>()) {
  const EVP_MD* md = algorithm == "sha1"     ? EVP_sha1()
                     : algorithm == "sha256" ? EVP_sha256()
                                             : nullptr;
  if (md == nullptr) throw std::invalid_argument("unsupported checksum algorithm " + algorithm);
  if (state_->context == nullptr || EVP_DigestInit_ex(state_->context, md, nullptr) != 1)
    throw std::runtime_error("checksum: cannot initialise OpenSSL digest");
}

ChunkDigest::~ChunkDigest() = default;

void ChunkDigest::update(const char* data, std::size_t size) {
  if (EVP_DigestUpdate(state_->context, data, size) != 1)
    throw std::runtime_error("checksum: digest update failed");
}

std::string ChunkDigest::finish() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_DigestFinal_ex(state_->context, digest, &length) != 1)
    throw std::runtime_error("checksum: digest finalisation failed");
  return std::string(reinterpret_cast<const char*>(digest), length);
}

// --- ResumableUploads --------------------------------------------------------------------

ResumableUploads::ResumableUploads(const DataDir& data, std::int64_t expiry_s)
    : dir_(data.root() / "resumable"), expiry_s_(expiry_s) {
  std::filesystem::create_directories(dir_);
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const std::filesystem::path& path = entry.path();
    const std::string id = path.stem().string();
    std::error_code ignored;
    if (path.extension() == ".tmp" || !isId(id)) {
      std::filesystem::remove(path, ignored);  // an .info never renamed into place
      continue;
    }
    if (path.extension() != ".info") continue;
    std::optional<ResumableInfo> info = parse(id, path);
    const bool has_part = std::filesystem::exists(partPath(id));
    // An unfinished record without its bytes cannot resume; a finished one needs none.
    if (!info || (!info->finished() && info->offset < info->length && !has_part)) {
      removeFiles(id);
      continue;
    }
    uploads_[id].info = *info;
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const std::string id = entry.path().stem().string();
    if (entry.path().extension() == ".part" && !uploads_.count(id)) {
      std::error_code ignored;
      std::filesystem::remove(entry.path(), ignored);
    }
  }
}

ResumableUploads::~ResumableUploads() = default;

std::filesystem::path ResumableUploads::partPath(const std::string& id) const {
  return dir_ / (id + ".part");
}

std::filesystem::path ResumableUploads::infoPath(const std::string& id) const {
  return dir_ / (id + ".info");
}

void ResumableUploads::saveInfo(const ResumableInfo& info) const {
  const std::filesystem::path tmp = dir_ / (info.id + ".tmp");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) throwErrno("create upload record");
  const std::string text = serialise(info);
  try {
    writeAll(fd, text.data(), text.size(), "write upload record");
    if (::fsync(fd) != 0) throwErrno("fsync upload record");
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) throwErrno("close upload record");
  if (::rename(tmp.c_str(), infoPath(info.id).c_str()) != 0) throwErrno("rename upload record");
  fsyncDir(dir_);
}

void ResumableUploads::removeFiles(const std::string& id) const {
  std::error_code ignored;
  std::filesystem::remove(infoPath(id), ignored);
  std::filesystem::remove(partPath(id), ignored);
}

ResumableInfo ResumableUploads::create(std::uint64_t length, std::string metadata,
                                       std::optional<std::string> idempotency_key) {
  ResumableInfo info;
  info.length = length;
  info.metadata = std::move(metadata);
  info.created_s = unixSeconds();
  info.expires_s = info.created_s + expiry_s_;
  int fd = -1;
  for (int attempt = 0; attempt < 8 && fd < 0; ++attempt) {
    info.id = randomName();
    fd = ::open(partPath(info.id).c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
    if (fd < 0 && errno != EEXIST) throwErrno("create upload file");
  }
  if (fd < 0) throw FileError("cannot create a unique upload file", EEXIST);
  ::close(fd);
  info.client_key = idempotency_key.has_value();
  info.idempotency_key = idempotency_key ? *idempotency_key : "tus:" + info.id;
  try {
    saveInfo(info);
  } catch (...) {
    removeFiles(info.id);
    throw;
  }
  const std::lock_guard lock(mutex_);
  uploads_[info.id].info = info;
  return info;
}

std::optional<ResumableInfo> ResumableUploads::find(const std::string& id) const {
  const std::lock_guard lock(mutex_);
  const auto it = uploads_.find(id);
  if (it == uploads_.end()) return std::nullopt;
  return it->second.info;
}

std::optional<ResumableInfo> ResumableUploads::findByKey(const std::string& key) const {
  const std::lock_guard lock(mutex_);
  for (const auto& [id, entry] : uploads_) {
    if (entry.info.client_key && entry.info.idempotency_key == key) return entry.info;
  }
  return std::nullopt;
}

std::uint64_t ResumableUploads::reservedBytes() const {
  const std::lock_guard lock(mutex_);
  std::uint64_t total = 0;
  for (const auto& [id, entry] : uploads_) {
    if (!entry.info.finished()) total += entry.info.length;
  }
  return total;
}

bool ResumableUploads::remove(const std::string& id) {
  const std::lock_guard lock(mutex_);
  const auto it = uploads_.find(id);
  if (it == uploads_.end() || it->second.held) return false;
  removeFiles(id);
  uploads_.erase(it);
  return true;
}

int ResumableUploads::sweep() {
  const std::int64_t now = unixSeconds();
  const std::lock_guard lock(mutex_);
  int removed = 0;
  for (auto it = uploads_.begin(); it != uploads_.end();) {
    if (!it->second.held && it->second.info.expires_s <= now) {
      removeFiles(it->first);
      it = uploads_.erase(it);
      ++removed;
    } else {
      ++it;
    }
  }
  return removed;
}

std::optional<ResumableUploads::Lease> ResumableUploads::acquire(const std::string& id) {
  const std::lock_guard lock(mutex_);
  const auto it = uploads_.find(id);
  if (it == uploads_.end()) throw std::out_of_range("no upload " + id);
  if (it->second.held) return std::nullopt;
  it->second.held = true;
  return Lease(*this, it->second.info);
}

// --- Lease -------------------------------------------------------------------------------

ResumableUploads::Lease::Lease(ResumableUploads& owner, ResumableInfo info)
    : owner_(&owner), info_(std::move(info)), written_(info_.offset) {}

ResumableUploads::Lease::Lease(Lease&& other) noexcept
    : owner_(other.owner_),
      info_(std::move(other.info_)),
      fd_(other.fd_),
      written_(other.written_),
      buffer_(std::move(other.buffer_)) {
  other.owner_ = nullptr;
  other.fd_ = -1;
}

ResumableUploads::Lease::~Lease() {
  if (fd_ >= 0) ::close(fd_);
  if (owner_ == nullptr) return;
  const std::lock_guard lock(owner_->mutex_);
  const auto it = owner_->uploads_.find(info_.id);
  if (it != owner_->uploads_.end()) it->second.held = false;
}

void ResumableUploads::Lease::open() {
  const std::filesystem::path path = owner_->partPath(info_.id);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) throwErrno("open upload file");
  const auto offset = static_cast<off_t>(info_.offset);
  if (::ftruncate(fd_, offset) != 0) throwErrno("truncate upload file");
  if (::lseek(fd_, offset, SEEK_SET) < 0) throwErrno("seek upload file");
  written_ = info_.offset;
  buffer_.reserve(kBufferBytes);
}

void ResumableUploads::Lease::write(const char* data, std::size_t size) {
  buffer_.append(data, size);
  written_ += size;
  if (buffer_.size() >= kBufferBytes) flush();
}

void ResumableUploads::Lease::flush() {
  writeAll(fd_, buffer_.data(), buffer_.size(), "write upload file");
  buffer_.clear();
}

void ResumableUploads::Lease::save() {
  owner_->saveInfo(info_);
  const std::lock_guard lock(owner_->mutex_);
  owner_->uploads_.at(info_.id).info = info_;
}

void ResumableUploads::Lease::commit() {
  if (written_ == info_.offset) return;
  flush();
  if (::fsync(fd_) != 0) throwErrno("fsync upload file");
  info_.offset = written_;
  save();
}

void ResumableUploads::Lease::discard() {
  buffer_.clear();
  written_ = info_.offset;
  if (::ftruncate(fd_, static_cast<off_t>(info_.offset)) != 0) throwErrno("truncate upload file");
  if (::lseek(fd_, static_cast<off_t>(info_.offset), SEEK_SET) < 0) throwErrno("seek upload file");
}

std::string ResumableUploads::Lease::sha256() {
  std::shared_ptr<Sha256> hash;
  std::uint64_t hashed = 0;
  {
    const std::lock_guard lock(owner_->mutex_);
    Entry& entry = owner_->uploads_.at(info_.id);
    if (!entry.hash) {
      entry.hash = std::make_shared<Sha256>();
      entry.hashed = 0;
    }
    hash = entry.hash;
    hashed = entry.hashed;
  }
  // Hashes what earlier requests (or a previous process) committed but this one has not read.
  const std::filesystem::path path = owner_->partPath(info_.id);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throwErrno("open upload file");
  std::string chunk(kBufferBytes, '\0');
  while (hashed < info_.offset) {
    const std::size_t want =
        static_cast<std::size_t>(std::min<std::uint64_t>(chunk.size(), info_.offset - hashed));
    const ssize_t n = ::pread(fd, chunk.data(), want, static_cast<off_t>(hashed));
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      ::close(fd);
      throw FileError("the upload file is shorter than its record", EIO);
    }
    hash->update(chunk.data(), static_cast<std::size_t>(n));
    hashed += static_cast<std::uint64_t>(n);
  }
  ::close(fd);
  const std::lock_guard lock(owner_->mutex_);
  Entry& entry = owner_->uploads_.at(info_.id);
  entry.hashed = hashed;
  if (hashed < info_.length) return {};
  // Final: a later call (a completion retried after a failure) hashes the file again.
  entry.hash.reset();
  entry.hashed = 0;
  return hash->hexDigest();
}

void ResumableUploads::Lease::stored(std::int64_t scan_id, std::int64_t job_id, bool replayed) {
  info_.scan_id = scan_id;
  info_.job_id = job_id;
  info_.replayed = replayed;
  save();
}

void ResumableUploads::Lease::refused(int status, const std::string& detail) {
  info_.refused_status = status;
  info_.refused_detail = detail;
  std::error_code ignored;
  std::filesystem::remove(owner_->partPath(info_.id), ignored);
  save();
}

}  // namespace towerscan::storage
