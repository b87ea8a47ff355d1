#include "api/Text.h"

#include <gtest/gtest.h>

namespace towerscan::api {
namespace {

TEST(TextTest, PercentDecodingKeepsSlashesAndDotsAsData) {
  EXPECT_EQ(percentDecode("..%2F..%2Fetc"), "../../etc");
  EXPECT_EQ(percentDecode("a%20b"), "a b");
  EXPECT_EQ(percentDecode("plain"), "plain");
  EXPECT_FALSE(percentDecode("bad%2"));
  EXPECT_FALSE(percentDecode("bad%zz"));
}

TEST(TextTest, Utf8ValidationRefusesMalformedSequences) {
  EXPECT_TRUE(isValidUtf8("Turm Süd 北塔"));
  EXPECT_FALSE(isValidUtf8("\xC3\x28"));
  EXPECT_FALSE(isValidUtf8("\xC0\xAF"));      // overlong '/'
  EXPECT_FALSE(isValidUtf8("\xED\xA0\x80"));  // surrogate
  EXPECT_FALSE(isValidUtf8("\xF0\x9F\x98"));  // truncated
}

TEST(TextTest, NamesAreRequiredBoundedAndPrintable) {
  EXPECT_EQ(nameProblem("segment", std::nullopt), "segment is required");
  EXPECT_EQ(nameProblem("tower", std::string()), "tower is required");
  EXPECT_EQ(nameProblem("tower", std::string(201, 'x')), "tower is longer than 200 bytes");
  EXPECT_EQ(nameProblem("tower", std::string("a\nb")), "tower contains a control character");
  EXPECT_EQ(nameProblem("tower", std::string("../../etc")), "");
  EXPECT_EQ(nameProblem("tower", std::string("'; DROP TABLE towers; --")), "");
}

TEST(TextTest, NamesMadeOnlyOfInvisibleCharactersAreRefused) {
  const std::string none =
      "tower has no visible character (only spaces, zero-width or direction marks)";
  EXPECT_EQ(nameProblem("tower", std::string("   ")), none);
  EXPECT_EQ(nameProblem("tower", std::string("\xE2\x80\x8B")), none);              // U+200B
  EXPECT_EQ(nameProblem("tower", std::string("\xE2\x80\xAE\xE2\x80\xAC")), none);  // RLO PDF
  EXPECT_EQ(nameProblem("tower", std::string("\xEF\xBB\xBF \xC2\xA0")), none);     // BOM NBSP
  EXPECT_EQ(nameProblem("tower", std::string(" T1 ")), "");
  EXPECT_EQ(nameProblem("tower", std::string("\xE5\xA1\x94")), "");  // 塔
}

TEST(TextTest, JsonDepthIgnoresBracketsInStrings) {
  EXPECT_EQ(jsonDepth(R"({"a": [1, {"b": "[[[["}]})"), 3);
  EXPECT_EQ(jsonDepth(std::string(1000, '[')), 1000);
  EXPECT_EQ(jsonDepth(R"("\"[")"), 0);
}

}  // namespace
}  // namespace towerscan::api
