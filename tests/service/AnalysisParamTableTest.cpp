#include "service/AnalysisParamTable.h"
#include "service/ReportJson.h"

#include "engine/core/Error.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace towerscan::service {
namespace {

using nlohmann::json;

// The method of every report before the parameters were nested, at the defaults: its
// fields must stay as they were, to the byte.
constexpr const char* kMethodBefore =
    R"({"alpha_mm":10.0,"alphas_mm":[5.0,10.0,20.0],"contour":"multiscale","corners":"linefit",)"
    R"("denoise":true,"denoise_leaf_mm":20.0,"denoise_max_voxels":30000,)"
    R"("denoise_min_typical_share":0.05,"extremum_gamma":0.0,"height_grid_cell_mm":100.0,)"
    R"("line_fit":{"band_far_mm":300.0,"band_near_mm":20.0,"corner_margin_mm":400.0,)"
    R"("side_tolerance_mm":25.0},"seed":1})";

TEST(AnalysisParamTable, TheMethodKeepsEveryFieldItHadByteForByte) {
  const json method = analysisJson({}, {}, {}).at("method");
  const json method_before = json::parse(kMethodBefore);
  for (const auto& [key, before] : method_before.items()) {
    ASSERT_TRUE(method.contains(key)) << key;
    if (before.is_object()) {
      for (const auto& [inner, value] : before.items())
        EXPECT_EQ(method[key].at(inner).dump(), value.dump()) << key << "." << inner;
    } else {
      EXPECT_EQ(method[key].dump(), before.dump()) << key;
    }
  }
}

// Each row set to a value of its own: a row naming another row's member, or a member the
// echo misses, shows as a wrong value.
TEST(AnalysisParamTable, EveryParameterIsSetByItsNameAndEchoedUnderIt) {
  engine::AnalysisParams params;
  const auto& table = analysisParamTable();
  std::set<std::string> names;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string name(table[i].name);
    EXPECT_TRUE(names.insert(name).second) << name << " twice";
    const std::string n = std::to_string(i + 2);
    const bool is_bool = std::holds_alternative<bool*>(table[i].field(params));
    const bool is_list = std::holds_alternative<std::vector<double>*>(table[i].field(params)) ||
                         std::holds_alternative<Eigen::Vector3d*>(table[i].field(params));
    std::string value = is_bool ? (i % 2 ? "false" : "true") : n;
    if (is_list) value.append(",").append(n).append(",").append(n);
    setAnalysisParam(params, name, value);
  }
  const json method = analysisJson({}, params, {.seed = 9, .threads = 3}).at("method");
  EXPECT_EQ(method.at("seed"), 9);
  EXPECT_FALSE(method.contains("threads"));  // the report is the same for any thread count
  for (std::size_t i = 0; i < table.size(); ++i) {
    std::string pointer(table[i].name);
    pointer.insert(0, 1, '/');
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    const json& value = method.at(json::json_pointer(pointer));
    if (value.is_boolean()) {
      EXPECT_EQ(value.get<bool>(), i % 2 == 0) << pointer;
    } else {
      const json& number = value.is_array() ? value.at(0) : value;
      EXPECT_EQ(number.get<double>(), static_cast<double>(i + 2)) << pointer;
    }
  }
}

TEST(AnalysisParamTable, TheStagesGetWhatIsSet) {
  engine::AnalysisParams params;
  setAnalysisParam(params, "denoising.ground.band_mm=31.5");
  setAnalysisParam(params, "faces.axis.up_hint=0,0,1");
  setAnalysisParam(params, "alphas_mm=4,8");
  setAnalysisParam(params, "denoise_max_voxels", "0");
  EXPECT_EQ(params.denoising.ground.band_mm, 31.5);
  EXPECT_EQ(params.faces.axis.up_hint, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(params.multiscale.alphas_mm, (std::vector<double>{4.0, 8.0}));
  EXPECT_EQ(params.voxel.max_voxels, 0U);
}

TEST(AnalysisParamTable, BadNamesAndValuesAreRefusedNamingThem) {
  engine::AnalysisParams params;
  for (const auto& [assignment, message] :
       {std::pair{"faces.band=1", "no analysis parameter \"faces.band\""},
        std::pair{"faces.band_mm=1mm", "faces.band_mm: \"1mm\" is not a number"},
        std::pair{"faces.band_mm=nan", "is not a number"},
        std::pair{"min_points=-1", "min_points: \"-1\" is not a whole number"},
        std::pair{"faces.axis.up_hint=0,1", "is not three numbers"},
        std::pair{"alphas_mm=5,,20", "is not a list of numbers"},
        std::pair{"denoise=1", "is not true or false"},
        std::pair{"denoise", "is not NAME=VALUE"}}) {
    try {
      setAnalysisParam(params, assignment);
      ADD_FAILURE() << assignment << " was taken";
    } catch (const engine::Error& e) {
      EXPECT_EQ(e.stage(), "params");
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace towerscan::service
