#include "engine/io/FormatName.h"

#include <gtest/gtest.h>

namespace towerscan::engine {
namespace {

TEST(FormatName, EveryNameReadsBackAsItsFormat) {
  for (const ScanFormat f :
       {ScanFormat::Ply, ScanFormat::Pcd, ScanFormat::Xyz, ScanFormat::Pts, ScanFormat::Csv,
        ScanFormat::Ptx, ScanFormat::Las, ScanFormat::Laz, ScanFormat::E57}) {
    EXPECT_EQ(formatFromName(formatName(f)), f) << formatName(f);
  }
  EXPECT_FALSE(formatFromName("PLY").has_value());
  EXPECT_FALSE(formatFromName("txt").has_value());
  EXPECT_FALSE(formatFromName("").has_value());
}

}  // namespace
}  // namespace towerscan::engine
