#include "engine/io/UnitsCheck.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

using ::testing::HasSubstr;

TEST(UnitsCheck, ASegmentInEitherUnitIsPlausible) {
  const Eigen::Vector3d segment(12600.0, 8400.0, 6000.0);
  EXPECT_FALSE(doubtUnits(segment, Units::Millimetres));
  EXPECT_FALSE(doubtUnits(segment, Units::Metres));
  // The bounds themselves are plausible; the largest side decides.
  EXPECT_FALSE(doubtUnits({kSmallestScanMm, 1.0, 1.0}, Units::Millimetres));
  EXPECT_FALSE(doubtUnits({1.0, kLargestScanMm, 1.0}, Units::Metres));
}

TEST(UnitsCheck, AMetreFileReadAsMillimetresLooksLikeMetres) {
  // A 25.6 m site scan whose numbers were taken as mm.
  const auto doubt = doubtUnits({25.596, 20.0, 8.0}, Units::Millimetres);
  ASSERT_TRUE(doubt);
  EXPECT_EQ(doubt->likely, Units::Metres);
  EXPECT_EQ(doubt->message,
            "read as millimetres, the scan is 25.6 mm across at most, too small for a tower "
            "segment (200 mm to 1 km): its numbers look like metres (25.6 m)");
}

TEST(UnitsCheck, AMillimetreFileReadAsMetresLooksLikeMillimetres) {
  const auto doubt = doubtUnits({12.6e6, 8.4e6, 6.0e6}, Units::Metres);
  ASSERT_TRUE(doubt);
  EXPECT_EQ(doubt->likely, Units::Millimetres);
  EXPECT_THAT(doubt->message, HasSubstr("12.6 km across at most, too large"));
  EXPECT_THAT(doubt->message, HasSubstr("look like millimetres (12.6 m)"));
}

TEST(UnitsCheck, NoUnitFitsAScanOfAlmostNothing) {
  const auto doubt = doubtUnits({0.05, 0.01, 0.0}, Units::Millimetres);
  ASSERT_TRUE(doubt);
  EXPECT_FALSE(doubt->likely);
  EXPECT_THAT(doubt->message,
              HasSubstr("too small for a tower segment (200 mm to 1 km) in either"));
}

}  // namespace
}  // namespace towerscan::engine
