#include "api/Stations.h"

#include "engine/core/Error.h"

#include <fstream>
#include <sstream>

namespace towerscan::api {
namespace {

using nlohmann::json;
constexpr const char* kStage = "stations";

[[noreturn]] void refuse(const std::string& message) {
  throw engine::Error(kStage, message);
}

bool isManifest(const std::string& argument) {
  const auto ext = std::filesystem::path(argument).extension().string();
  return ext == ".json" || ext == ".JSON";
}

}  // namespace

Eigen::Matrix4d transformFromJson(const json& value, const std::string& what) {
  std::vector<double> numbers;
  const auto take = [&](const json& v) {
    if (!v.is_number()) refuse(what + ": the transform holds a non-number (" + v.dump() + ")");
    numbers.push_back(v.get<double>());
  };
  if (value.is_array() && value.size() == 4 && value[0].is_array()) {
    for (const auto& row : value) {
      if (!row.is_array() || row.size() != 4) {
        refuse(what + ": the transform must be 4 rows of 4 numbers (row-major)");
      }
      for (const auto& v : row) take(v);
    }
  } else if (value.is_array() && value.size() == 16) {
    for (const auto& v : value) take(v);
  } else {
    refuse(what + ": the transform must be 4 rows of 4 numbers, or 16 numbers, row-major");
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = numbers[static_cast<std::size_t>(4 * r + c)];
  }
  return m;
}

StationList readStationManifest(const std::filesystem::path& manifest) {
  const std::string name = manifest.string();
  std::ifstream in(manifest);
  if (!in) {
    throw engine::Error(kStage, name + ": cannot open the station manifest",
                        engine::ErrorKind::NotFound);
  }
  std::stringstream text;
  text << in.rdbuf();
  json doc;
  try {
    doc = json::parse(text.str());
  } catch (const json::parse_error& e) {
    refuse(name + ": the station manifest is not valid JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("stations") || !doc["stations"].is_array() ||
      doc["stations"].empty()) {
    refuse(name + ": the station manifest needs a non-empty \"stations\" array");
  }
  StationList list;
  std::string units_source;
  const auto agree = [&](const json& v, const std::string& source) {
    if (!v.is_string() || !engine::parseUnits(v.get<std::string>())) {
      refuse(name + ": " + source + ": units must be \"mm\" or \"m\"");
    }
    const engine::Units units = *engine::parseUnits(v.get<std::string>());
    if (list.units && *list.units != units) {
      refuse(name + ": mixed units: " + source + " says " + v.get<std::string>() + " but " +
             units_source + " says " + (*list.units == engine::Units::Metres ? "m" : "mm") +
             "; all stations of a scan share one unit");
    }
    list.units = units;
    units_source = source;
  };
  if (doc.contains("units")) agree(doc["units"], "the manifest");
  const std::filesystem::path base = manifest.parent_path();
  for (std::size_t i = 0; i < doc["stations"].size(); ++i) {
    const json& entry = doc["stations"][i];
    const std::string what = name + ": station " + std::to_string(i + 1);
    if (!entry.is_object() || !entry.contains("file") || !entry["file"].is_string()) {
      refuse(what + " needs a \"file\"");
    }
    engine::StationFile file;
    const std::string given = entry["file"].get<std::string>();
    file.path =
        std::filesystem::path(given).is_absolute() ? std::filesystem::path(given) : base / given;
    file.label = given;
    if (!std::filesystem::is_regular_file(file.path)) {
      throw engine::Error(kStage, what + ": " + file.path.string() + " does not exist",
                          engine::ErrorKind::NotFound);
    }
    if (entry.contains("units")) agree(entry["units"], "station " + std::to_string(i + 1));
    if (entry.contains("transform")) {
      file.transform = transformFromJson(entry["transform"], what + " (" + given + ")");
    }
    list.files.push_back(std::move(file));
  }
  return list;
}

StationList stationList(const std::vector<std::string>& arguments) {
  if (arguments.size() == 1 && isManifest(arguments[0])) return readStationManifest(arguments[0]);
  StationList list;
  for (const auto& argument : arguments) {
    if (isManifest(argument)) {
      refuse(argument + ": a station manifest stands alone, not among scan files");
    }
    engine::StationFile file;
    file.path = argument;
    file.label = std::filesystem::path(argument).filename().string();
    list.files.push_back(std::move(file));
  }
  return list;
}

}  // namespace towerscan::api
