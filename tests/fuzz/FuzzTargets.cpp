#include "tests/fuzz/FuzzTargets.h"

#include "api/Problem.h"
#include "api/RequestBodies.h"
#include "engine/core/Error.h"
#include "engine/io/E57Format.h"
#include "engine/io/ScanReader.h"

#include <sys/mman.h>
#include <unistd.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace towerscan::fuzz {
namespace {

/// The readers take a path and map it, so each input becomes an anonymous in-memory file.
class MemoryFile {
 public:
  MemoryFile(const std::uint8_t* data, std::size_t size)
      : fd_(::memfd_create("fuzz-input", MFD_CLOEXEC)) {
    if (fd_ < 0) throw std::runtime_error("memfd_create failed");
    std::size_t written = 0;
    while (written < size) {
      const ssize_t n = ::write(fd_, data + written, size - written);
      if (n <= 0) {
        ::close(fd_);
        throw std::runtime_error("cannot write the fuzz input");
      }
      written += static_cast<std::size_t>(n);
    }
  }
  ~MemoryFile() { ::close(fd_); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;

  [[nodiscard]] std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

 private:
  int fd_;
};

Outcome readAs(const std::uint8_t* data, std::size_t size, engine::ScanFormat format) {
  const MemoryFile file(data, size);
  engine::ReadParams params;
  params.format = format;
  try {
    const engine::ScanData scan = engine::readScan(file.path(), params);
    // A reader must never hand back an empty or non-finite cloud.
    if (scan.cloud.points.empty()) throw std::logic_error("readScan returned no points");
    for (const auto& p : scan.cloud.points) {
      if (!p.allFinite()) throw std::logic_error("readScan returned a non-finite point");
    }
    return Outcome::Accepted;
  } catch (const engine::Error&) {
    return Outcome::Rejected;
  }
}

}  // namespace

Outcome fuzzPly(const std::uint8_t* data, std::size_t size) {
  return readAs(data, size, engine::ScanFormat::Ply);
}
Outcome fuzzPcd(const std::uint8_t* data, std::size_t size) {
  return readAs(data, size, engine::ScanFormat::Pcd);
}
Outcome fuzzText(const std::uint8_t* data, std::size_t size) {
  return readAs(data, size, engine::ScanFormat::Xyz);
}
Outcome fuzzPtx(const std::uint8_t* data, std::size_t size) {
  return readAs(data, size, engine::ScanFormat::Ptx);
}
Outcome fuzzLas(const std::uint8_t* data, std::size_t size) {
  return readAs(data, size, engine::ScanFormat::Las);
}
Outcome fuzzE57(const std::uint8_t* data, std::size_t size) {
  // Every page carries a CRC; rewrite them so that mutations reach the structure behind them.
  namespace e57 = engine::e57_detail;
  std::vector<std::uint8_t> file(data, data + size);
  for (std::size_t page = 0; page + e57::kPageBytes <= file.size(); page += e57::kPageBytes) {
    const std::uint32_t crc = e57::crc32c(file.data() + page, e57::kPageDataBytes);
    for (std::size_t i = 0; i < 4; ++i) {
      file[page + e57::kPageDataBytes + i] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
    }
  }
  return readAs(file.data(), file.size(), engine::ScanFormat::E57);
}

Outcome fuzzCheckBody(const std::uint8_t* data, std::size_t size) {
  try {
    const api::CheckRequest request =
        api::parseCheckRequest(std::string_view(reinterpret_cast<const char*>(data), size));
    if (request.upper_scan <= 0 || request.lower_scan <= 0 ||
        request.upper_scan == request.lower_scan ||
        (request.tolerance_mm && !(*request.tolerance_mm > 0.0))) {
      throw std::logic_error("parseCheckRequest accepted an invalid request");
    }
    return Outcome::Accepted;
  } catch (const api::ApiError& e) {
    // A bad body is the client's fault: never a 5xx.
    if (e.status() < 400 || e.status() >= 500) throw;
    return Outcome::Rejected;
  }
}

Outcome fuzzStationTransform(const std::uint8_t* data, std::size_t size) {
  try {
    const Eigen::Matrix4d m = api::parseStationTransform(
        std::string_view(reinterpret_cast<const char*>(data), size), "transform_1", 1.0);
    if (!m.allFinite())
      throw std::logic_error("parseStationTransform accepted a non-finite matrix");
    return Outcome::Accepted;
  } catch (const api::ApiError& e) {
    if (e.status() < 400 || e.status() >= 500) throw;
    return Outcome::Rejected;
  }
}

}  // namespace towerscan::fuzz
