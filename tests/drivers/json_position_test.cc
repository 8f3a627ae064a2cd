// stride_json_position: JSON pointer -> line/column (shared by the firmware's
// configuration loader and simhost's scenario parser).
#include <gtest/gtest.h>

#include <string>

#include "stride/drivers/json_position.h"

using namespace stride::json_position;

TEST(JsonPosition, ValuesKeysParentsAndEscapes) {
  const std::string t = "{\n  \"a\": 1,\n  \"b\": {\"c\": [10, {\"d\": true}]},\n  \"x/y~z\": \"s\"\n}\n";
  const PositionIndex idx(t);
  int line = 0, col = 0;
  line_column(t, idx.offset("/a"), line, col);
  EXPECT_EQ(line, 2);
  EXPECT_EQ(col, 8);
  line_column(t, idx.keyOffset("/a"), line, col);
  EXPECT_EQ(line, 2);
  EXPECT_EQ(col, 3);
  EXPECT_EQ(t.substr(idx.offset("/b/c/1/d"), 4), "true");
  EXPECT_EQ(t.substr(idx.offset("/b/c/0"), 2), "10");
  EXPECT_EQ(t[idx.offset("/b/missing")], '{');              // a missing field: its parent object
  EXPECT_EQ(t[idx.offset("/b/c/7")], '[');                  // a missing element: its array
  EXPECT_EQ(t.substr(idx.offset("/x~1y~0z"), 3), "\"s\"");  // RFC 6901 escapes
  EXPECT_EQ(idx.offset(""), 0u);
  EXPECT_EQ(line_of(t, idx.offset("/x~1y~0z")), 4);
  EXPECT_EQ(line_of(t, 100000), 6);  // past the end: the end
}

TEST(JsonPosition, MalformedTextStopsSafely) {
  for (const std::string t :
       {"{", "[", "{\"a\"", "{\"a\": [1, 2", "[[[[", "{1: 2}", "\"abc", "", "]]]", "{\"a\":}"}) {
    const PositionIndex idx(t);
    EXPECT_LE(idx.offset("/a/0"), t.size()) << t;
  }
  const std::string deep(100000, '[');  // no stack overflow
  const PositionIndex idx(deep);
  EXPECT_EQ(idx.offset("/0/0"), 2u);
}
