#include "api/RequestBodies.h"

#include "api/Problem.h"
#include "api/Stations.h"
#include "api/Text.h"
#include "engine/core/Error.h"
#include "engine/registration/Stations.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <tuple>
#include <vector>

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
  // nlohmann keeps the last of two equal keys; a client meaning the first would get an
  // answer to another question, so duplicates are refused.
  std::vector<std::set<std::string>> keys;
  const json::parser_callback_t no_duplicates = [&keys](int, json::parse_event_t event,
                                                        json& parsed) {
    if (event == json::parse_event_t::object_start) {
      keys.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      keys.pop_back();
    } else if (event == json::parse_event_t::key &&
               !keys.back().insert(parsed.get<std::string>()).second) {
      throw ApiError(400, "the JSON body repeats the key \"" + parsed.get<std::string>() + "\"");
    }
    return true;
  };
  try {
    return json::parse(text, no_duplicates);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e400
    throw ApiError(400, std::string("the body is not valid JSON: ") + e.what());
  }
}

namespace {

double toleranceField(const json& body) {
  const json& v = body.at("tolerance_mm");
  if (!v.is_number()) throw ApiError(400, "tolerance_mm must be a number");
  const double tolerance = v.get<double>();
  if (!(tolerance > 0.0 && tolerance < 1e6)) {
    throw ApiError(400, "tolerance_mm must be above 0");
  }
  return tolerance;
}

}  // namespace

void refuseUnknownKeys(const json& body, std::initializer_list<std::string_view> known) {
  for (const auto& [key, value] : body.items()) {
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string names;
    for (const std::string_view k : known) names += (names.empty() ? "" : ", ") + std::string(k);
    throw ApiError(
        400, "unknown key \"" + key.substr(0, 64) + "\" in the body (it takes " + names + ")");
  }
}

TowerRequest parseTowerRequest(std::string_view text) {
  const json body = parseJsonBody(text);
  if (!body.is_object()) throw ApiError(400, "the body must be a JSON object");
  refuseUnknownKeys(body, {"tolerance_mm", "verticality_ratio", "verticality_mm", "corner_step_mm",
                           "min_contact_ratio", "max_shim_mm", "callback_url"});
  if (body.empty()) {
    throw ApiError(400,
                   "the body needs tolerance_mm or an erection tolerance (verticality_ratio, "
                   "verticality_mm, corner_step_mm, min_contact_ratio, max_shim_mm), each a "
                   "number or null for the default, or callback_url");
  }
  TowerRequest request;
  request.sets_callback = body.contains("callback_url");
  if (request.sets_callback && !body.at("callback_url").is_null()) {
    if (!body.at("callback_url").is_string())
      throw ApiError(400, "callback_url must be a URL string, or null for no callbacks");
    request.callback_url = body.at("callback_url").get<std::string>();
  }
  request.sets_tolerance = body.contains("tolerance_mm");
  if (request.sets_tolerance && !body.at("tolerance_mm").is_null())
    request.tolerance_mm = toleranceField(body);
  // name, lowest, highest (as said in the message), whether the lowest itself is refused.
  const std::tuple<const char*, double, double, const char*, bool> ranges[] = {
      {"verticality_ratio", 0.0, 1e7, "above 0 to 1e7", true},
      {"verticality_mm", 0.0, 1e6, "from 0 to 1e6", false},
      {"corner_step_mm", 0.0, 1e6, "from 0 to 1e6", false},
      {"min_contact_ratio", 0.0, 1.0, "from 0 to 1", false},
      {"max_shim_mm", 0.0, 1e3, "from 0 to 1000", false}};
  for (const auto& [name, lo, hi, range, open] : ranges) {
    if (!body.contains(name)) continue;
    const json& v = body.at(name);
    if (v.is_null()) {
      request.erection.emplace_back(name, std::nullopt);
      continue;
    }
    const double x = v.is_number() ? v.get<double>() : std::nan("");
    if (!(open ? x > lo : x >= lo) || !(x <= hi)) {
      throw ApiError(
          400, std::string(name) + " must be a number " + range + ", or null for the default");
    }
    request.erection.emplace_back(name, x);
  }
  return request;
}

CheckRequest parseCheckRequest(std::string_view text) {
  const json body = parseJsonBody(text);
  if (!body.is_object()) throw ApiError(400, "the body must be a JSON object");
  refuseUnknownKeys(body,
                    {"upper_scan", "lower_scan", "tolerance_mm", "mode", "rule", "contact_gap_mm"});
  CheckRequest request;
  request.upper_scan = scanIdField(body, "upper_scan");
  request.lower_scan = scanIdField(body, "lower_scan");
  if (body.contains("tolerance_mm")) request.tolerance_mm = toleranceField(body);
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
    for (int axis = 0; axis < 3; ++axis) {
      const double mm = m(axis, 3) * mm_per_unit;
      if (!(std::abs(mm) <= kMaxTranslationMm)) {
        char why[96];
        std::snprintf(why, sizeof why, ": the %c translation %g mm is beyond +-%g mm", "xyz"[axis],
                      mm, kMaxTranslationMm);
        throw ApiError(422, what + why);
      }
    }
    (void)engine::rigidTransform(m, mm_per_unit, what);
    return m;
  } catch (const engine::Error& e) {
    throw ApiError(422, e.message());
  }
}

}  // namespace towerscan::api
