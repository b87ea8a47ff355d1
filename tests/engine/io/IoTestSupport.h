#pragma once
/// Helpers for the scan reader and writer tests: binary fields and error capture.

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>

namespace towerscan::testing {

/// Appends `value` as raw bytes, little endian, or big endian when `big`.
template <typename T>
void put(std::string& bytes, T value, bool big = false) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big == (std::endian::native == std::endian::little)) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
  }
  bytes.append(raw, sizeof(T));
}

/// Writes `value` as raw little-endian bytes at `offset` (which must exist).
template <typename T>
void poke(std::string& bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

/// Runs `action`, which must throw engine::Error; returns it (a default Error if it did not throw).
inline engine::Error errorFrom(const std::function<void()>& action) {
  try {
    action();
  } catch (const engine::Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected an engine::Error";
  return engine::Error("none", "no error was thrown", engine::ErrorKind::Internal);
}

}  // namespace towerscan::testing
