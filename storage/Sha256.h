#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

namespace towerscan::storage {

/// Incremental SHA-256 (OpenSSL's), for hashing uploads as they stream to disk.
/// Not thread-safe; one instance per stream.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void update(const void* data, std::size_t size);
  void update(std::string_view bytes) { update(bytes.data(), bytes.size()); }
  /// Lower-case hex digest; the hasher cannot be updated afterwards.
  [[nodiscard]] std::string hexDigest();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace towerscan::storage
