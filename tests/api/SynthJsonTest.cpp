#include "api/SynthJson.h"

#include <gtest/gtest.h>

namespace towerscan::api {
namespace {

TEST(SynthJson, TruthDocumentNamesTheFilesAndRoundTripsTheFaces) {
  engine::SynthParams params;
  params.points = 20'000;
  params.chamfer_mm = 250.0;
  params.yaw_deg = 190.0;
  const engine::SynthPair pair = engine::synthesizePair(params);
  SynthFiles files;
  files.upper_ptx = "upper.ptx";
  const nlohmann::json doc = synthTruthJson(pair, params, files);
  EXPECT_EQ(doc.at("upper").at("file"), "upper.ply");
  EXPECT_EQ(doc.at("upper").at("ptx"), "upper.ptx");
  EXPECT_TRUE(doc.at("lower").at("ptx").is_null());
  EXPECT_EQ(doc.at("parameters").at("yaw_deg"), 190.0);
  ASSERT_EQ(doc.at("corner_errors").size(), 4U);
  EXPECT_EQ(doc.at("corner_errors").at(2).at("corner"), "top_right");
  EXPECT_DOUBLE_EQ(doc.at("corner_errors").at(2).at("dz_mm").get<double>(),
                   pair.errors[2].delta_mm.z());

  const engine::FaceTruth back = faceTruthFromJson(doc.at("lower").at("face"));
  const engine::FaceTruth& face = pair.lower.face;
  EXPECT_EQ(back.side, engine::FaceSide::Lower);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(back.corners_mm[k], face.corners_mm[k]);
    EXPECT_EQ(back.corners_plan_mm[k], face.corners_plan_mm[k]);
  }
  EXPECT_EQ(back.outline_mm.size(), 8U);
  EXPECT_EQ(back.frame.x_axis, face.frame.x_axis);
  EXPECT_EQ(back.plane.normal, face.plane.normal);
  EXPECT_DOUBLE_EQ(back.length_mm, face.length_mm);
}

}  // namespace
}  // namespace towerscan::api
