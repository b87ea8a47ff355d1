#pragma once
/// Parsing of JSON request bodies, apart from the handlers so that the fuzz targets in
/// tests/fuzz call the very code the server runs. Failures throw ApiError (4xx).

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace towerscan::api {

/// The document of a non-empty JSON body. 400 for an empty body, nesting deeper than 16,
/// a key repeated in one object or invalid JSON. The size limit is the reader's (the handler counts
/// bytes as they come).
[[nodiscard]] nlohmann::json parseJsonBody(std::string_view text);

/// POST /api/v1/assembly-checks.
struct CheckRequest {
  std::int64_t upper_scan = 0;
  std::int64_t lower_scan = 0;
  /// Corner tolerance, mm; none: the tower's (PUT /api/v1/towers/{tower}), else the server's.
  std::optional<double> tolerance_mm;
  /// "seated" (default) or "site".
  std::string mode = "seated";
  /// "least_squares_corners" (default), "centroid_long_sides" or "minimax_corners".
  std::string rule = "least_squares_corners";
  /// Contact threshold of the gap map, mm; 0.5 when the body has none.
  double contact_gap_mm = 0.5;
};

/// 400 naming the first key of `body` (an object) that is not in `known`: a misspelt
/// option must not be taken silently as its default.
void refuseUnknownKeys(const nlohmann::json& body, std::initializer_list<std::string_view> known);

/// 400 unless the body is an object with positive integer upper_scan and lower_scan and,
/// optionally, a tolerance_mm in (0, 1e6), a mode, a rule and a contact_gap_mm in (0, 100),
/// and nothing else; 422 when both name the same scan.
[[nodiscard]] CheckRequest parseCheckRequest(std::string_view text);

/// PUT /api/v1/towers/{tower}.
struct TowerRequest {
  /// Whether the body names tolerance_mm; a field it leaves out keeps the tower's value.
  bool sets_tolerance = false;
  /// The tolerance of the tower's checks, mm; none (JSON null): the server's default.
  std::optional<double> tolerance_mm;
  /// The erection fields the body names, by name (storage::TowerErectionRow's), each none
  /// (JSON null): the server's default.
  std::vector<std::pair<std::string, std::optional<double>>> erection;
  /// Whether the body names callback_url; none (JSON null): no callbacks. The caller checks
  /// it against the allow-list.
  bool sets_callback = false;
  std::optional<std::string> callback_url;
};

/// 400 unless the body is an object holding at least one of tolerance_mm (a number in
/// (0, 1e6)), verticality_ratio (> 0), verticality_mm, corner_step_mm, max_shim_mm (>= 0) and
/// min_contact_ratio (0 to 1), each a number or null, and callback_url (a string or null), and
/// nothing else.
[[nodiscard]] TowerRequest parseTowerRequest(std::string_view text);

/// A station's `transform_N` part of a multi-station upload: a rigid 4×4 matrix, row-major,
/// translation in the scan's units (`mm_per_unit` converts). 400 naming `what` when it is not
/// JSON; 422 unless it is 4 rows of 4 numbers (or 16 numbers) forming a rigid matrix whose
/// translation is within kMaxTranslationMm on each axis.
/// The largest station translation accepted, mm per axis: 1e10 mm (10 000 km) is the
/// largest UTM northing, so any georeferenced frame fits, while 1e308 (which overflows once
/// converted from metres) is refused at upload instead of failing the analysis later.
inline constexpr double kMaxTranslationMm = 1e10;

[[nodiscard]] Eigen::Matrix4d parseStationTransform(std::string_view text, const std::string& what,
                                                    double mm_per_unit);

}  // namespace towerscan::api
