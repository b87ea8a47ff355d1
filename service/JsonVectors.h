#pragma once
/// Eigen vectors as JSON arrays, shared by every document of the API.

#include "engine/core/Error.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace towerscan::service {

[[nodiscard]] inline nlohmann::json vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
[[nodiscard]] inline nlohmann::json vec(const Eigen::Vector2d& v) {
  return nlohmann::json::array({v.x(), v.y()});
}

/// Throws Error(stage, …) when `j` is not an array of three numbers.
[[nodiscard]] inline Eigen::Vector3d vec3(const nlohmann::json& j, const char* stage = "report") {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw engine::Error(stage, "expected [x, y, z]");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}
/// Throws Error(stage, …) when `j` is not an array of two numbers.
[[nodiscard]] inline Eigen::Vector2d vec2(const nlohmann::json& j, const char* stage = "report") {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
    throw engine::Error(stage, "expected [x, y]");
  return {j[0].get<double>(), j[1].get<double>()};
}

}  // namespace towerscan::service
