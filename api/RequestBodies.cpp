#include "api/RequestBodies.h"

#include "api/Problem.h"
#include "api/Stations.h"
#include "api/Text.h"
#include "engine/core/Error.h"
#include "engine/registration/Stations.h"

#include <string>

namespace towerscan::api {
namespace {

using nlohmann::json;

constexpr int kMaxJsonDepth = 16;

std::int64_t scanIdField(const json& body, const char* key) {
  if (!body.contains(key)) throw ApiError(400, std::string(key) + " is required");
  const json& v = body.at(key);
  // 2^63 and above parse as unsigned and wrap to negative here, so they are refused too.
  if (!v.is_number_integer() || v.get<std::int64_t>() <= 0) {
    throw ApiError(400, std::string(key) + " must be a positive integer scan id");
  }
  return v.get<std::int64_t>();
}

}  // namespace

json parseJsonBody(std::string_view text) {
  if (text.empty()) throw ApiError(400, "a JSON body is required");
  if (jsonDepth(text) > kMaxJsonDepth) throw ApiError(400, "the JSON body is nested too deeply");
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e400
    throw ApiError(400, std::string("the body is not valid JSON: ") + e.what());
  }
}

CheckRequest parseCheckRequest(std::string_view text) {
  const json body = parseJsonBody(text);
  if (!body.is_object()) throw ApiError(400, "the body must be a JSON object");
  CheckRequest request;
  request.upper_scan = scanIdField(body, "upper_scan");
  request.lower_scan = scanIdField(body, "lower_scan");
  if (body.contains("tolerance_mm")) {
    const json& v = body.at("tolerance_mm");
    if (!v.is_number()) throw ApiError(400, "tolerance_mm must be a number");
    request.tolerance_mm = v.get<double>();
    if (!(request.tolerance_mm > 0.0 && request.tolerance_mm < 1e6)) {
      throw ApiError(400, "tolerance_mm must be above 0");
    }
  }
  if (body.contains("mode")) {
    const json& v = body.at("mode");
    if (!v.is_string() || (v != "seated" && v != "site"))
      throw ApiError(400, "mode must be \"seated\" or \"site\"");
    request.mode = v.get<std::string>();
  }
  if (body.contains("rule")) {
    const json& v = body.at("rule");
    if (!v.is_string() ||
        (v != "least_squares_corners" && v != "centroid_long_sides" && v != "minimax_corners"))
      throw ApiError(400,
                     "rule must be least_squares_corners, centroid_long_sides or minimax_corners");
    request.rule = v.get<std::string>();
  }
  if (body.contains("contact_gap_mm")) {
    const json& v = body.at("contact_gap_mm");
    if (!v.is_number()) throw ApiError(400, "contact_gap_mm must be a number");
    request.contact_gap_mm = v.get<double>();
    if (!(request.contact_gap_mm > 0.0 && request.contact_gap_mm < 100.0))
      throw ApiError(400, "contact_gap_mm must be above 0 and below 100");
  }
  if (request.upper_scan == request.lower_scan) {
    throw ApiError(422, "upper_scan and lower_scan are the same scan");
  }
  return request;
}

Eigen::Matrix4d parseStationTransform(std::string_view text, const std::string& what,
                                      double mm_per_unit) {
  json value;
  try {
    value = parseJsonBody(text);
  } catch (const ApiError&) {
    throw ApiError(400,
                   what + " is not JSON: a 4x4 matrix, row-major, as [[...], [...], [...], [...]]");
  }
  try {
    const Eigen::Matrix4d m = transformFromJson(value, what);
    (void)engine::rigidTransform(m, mm_per_unit, what);
    return m;
  } catch (const engine::Error& e) {
    throw ApiError(422, e.message());
  }
}

}  // namespace towerscan::api
