#pragma once
/// How a run executes, apart from what it computes: given once to a whole pipeline, which
/// hands it to every stage that draws random numbers or runs parallel loops.

#include <cstdint>

namespace towerscan::engine {

struct Execution {
  /// Seed for every random stage; the same input and seed give the same report.
  std::uint64_t seed = 1;
  /// Threads the engine's parallel loops may use (the report is the same for any count).
  int threads = 1;
};

}  // namespace towerscan::engine
