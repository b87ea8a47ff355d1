#pragma once
/// The station_files.transform_json column: a 4×4 matrix as a JSON array, row-major.

#include <array>
#include <string>
#include <string_view>

namespace towerscan::storage {

/// A 4×4 matrix, row-major.
using Transform = std::array<double, 16>;

/// `[[m00,m01,m02,m03],…]`, each number in its shortest form that reads back exactly.
[[nodiscard]] std::string transformColumn(const Transform& m);

/// The matrix of a column written by transformColumn(), or of 16 numbers in one array
/// (older rows keep the client's shape). Throws std::runtime_error for anything else.
[[nodiscard]] Transform transformFromColumn(std::string_view text);

}  // namespace towerscan::storage
