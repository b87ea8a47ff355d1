#pragma once

#include <chrono>

namespace towerscan::engine {

/// Wall-clock milliseconds since construction; stages use it for their `elapsed_ms`.
class Stopwatch {
 public:
  [[nodiscard]] double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace towerscan::engine
