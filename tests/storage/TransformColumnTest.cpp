#include "storage/TransformColumn.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace towerscan::storage {
namespace {

constexpr Transform kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

TEST(TransformColumn, WritesRowsAndReadsBackEveryBit) {
  Transform m = kIdentity;
  m[3] = 5.0;
  EXPECT_EQ(transformColumn(m), "[[1,0,0,5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]");
  m[0] = 0.1 + 0.2;  // not a short decimal: the shortest exact form keeps it
  m[6] = -1.0 / 3.0;
  m[11] = 1234567.891;
  EXPECT_EQ(transformFromColumn(transformColumn(m)), m);
}

TEST(TransformColumn, ReadsTheShapesOlderRowsHold) {
  Transform m = kIdentity;
  m[7] = -2.5e3;
  EXPECT_EQ(transformFromColumn("[1,0,0,0, 0,1,0,-2500, 0,0,1,0, 0,0,0,1]"), m);
  EXPECT_EQ(transformFromColumn(" [[1, 0, 0, 0], [0, 1, 0, -2.5E3], [0,0,1,0], [0,0,0,1]] "), m);
}

TEST(TransformColumn, RefusesAnythingButSixteenNumbers) {
  for (const char* bad :
       {"", "[]", "[[1,0,0,0],[0,1,0,0],[0,0,1,0]]", "[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1,7]",
        "[[[1]]]", "[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,x]", "[1,0,0,0,0,1,0,0],[0,0,1,0,0,0,0,1]",
        "[1 0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]", "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"}) {
    EXPECT_THROW((void)transformFromColumn(bad), std::runtime_error) << bad;
  }
}

}  // namespace
}  // namespace towerscan::storage
