#pragma once
/// The fuzz entry points, shared by the libFuzzer executables (clang, TOWERSCAN_FUZZ=ON) and
/// the gcc-built replay test in ctest. Each feeds one input to the code the server runs and
/// returns how it was taken; a crash, a hang or any other exception is a bug.

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace towerscan::fuzz {

enum class Outcome {
  Accepted,  ///< parsed into a result
  Rejected,  ///< refused with engine::Error or a 4xx ApiError
};

/// One entry point per reader (the bytes are a scan file read through engine::readScan with
/// the format forced) and per JSON request body.
using Target = Outcome (*)(const std::uint8_t* data, std::size_t size);

struct NamedTarget {
  /// Also the folder name under tests/fuzz/corpus and tests/fuzz/regressions.
  std::string_view name;
  Target run;
};

Outcome fuzzPly(const std::uint8_t* data, std::size_t size);
Outcome fuzzPcd(const std::uint8_t* data, std::size_t size);
/// XYZ, PTS and CSV (one reader).
Outcome fuzzText(const std::uint8_t* data, std::size_t size);
Outcome fuzzPtx(const std::uint8_t* data, std::size_t size);
Outcome fuzzLas(const std::uint8_t* data, std::size_t size);
Outcome fuzzE57(const std::uint8_t* data, std::size_t size);
/// The POST /api/v1/assembly-checks body.
Outcome fuzzCheckBody(const std::uint8_t* data, std::size_t size);
/// A multi-station upload's transform_N part.
Outcome fuzzStationTransform(const std::uint8_t* data, std::size_t size);

/// Every target above, by name.
inline constexpr NamedTarget kTargets[] = {
    {"ply", fuzzPly},
    {"pcd", fuzzPcd},
    {"text", fuzzText},
    {"ptx", fuzzPtx},
    {"las", fuzzLas},
    {"e57", fuzzE57},
    {"check_body", fuzzCheckBody},
    {"station_transform", fuzzStationTransform},
};

}  // namespace towerscan::fuzz
