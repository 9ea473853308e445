#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"

namespace glint::protocol {
namespace {

using nlohmann::json;

Problem parseProblem(std::string_view text) {
  Result<json> r = parseJson(text);
  EXPECT_FALSE(r.ok()) << text << " parsed";
  return r ? Problem{} : r.problems().front();
}

TEST(ParseJson, ParsesValidText) {
  Result<json> r = parseJson(R"({"a": [1, -2, 3.5, "x", true, null], "b": {"c": {}}})");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r.value(), json::parse(R"({"a": [1, -2, 3.5, "x", true, null], "b": {"c": {}}})"));
  EXPECT_TRUE(r->at("a").at(0).is_number_unsigned());
  EXPECT_TRUE(r->at("a").at(1).is_number_integer());
  EXPECT_EQ(parseJson("42").value(), json(42));
  EXPECT_EQ(parseJson("  [ ]  ").value(), json::array());
}

TEST(ParseJson, ReportsLineAndColumn) {
  const Problem p = parseProblem("{\n  \"a\": 1,\n  \"b\": x\n}");
  EXPECT_EQ(p.pointer, "");
  EXPECT_EQ(p.message,
            "invalid JSON at line 3, column 8: syntax error while parsing value - invalid "
            "literal; last read: '\"b\": x'");
  EXPECT_EQ(parseProblem("tru").message,
            "invalid JSON at line 1, column 4: syntax error while parsing value - invalid "
            "literal; last read: 'tru'");
  EXPECT_EQ(parseProblem("").message.substr(0, 34), "invalid JSON at line 1, column 1: ");
  EXPECT_EQ(parseProblem("[1, 2").message,
            "invalid JSON at line 1, column 6: syntax error while parsing array - unexpected end "
            "of input; expected ']'");
}

TEST(ParseJson, RejectsWhatRfc8259Rejects) {
  for (const char* text : {"{\"a\": 1,}", "[1, 2,]", "// comment\n1", "{'a': 1}", "NaN", "Infinity",
                           "01", "{\"a\" 1}", "\"\xff\"", "[1] [2]"}) {
    const Problem p = parseProblem(text);
    EXPECT_EQ(p.message.rfind("invalid JSON at line ", 0), 0u) << text << ": " << p.message;
  }
}

TEST(ParseJson, NumberOverflowIsAnErrorWithPosition) {
  EXPECT_EQ(parseProblem("[1,\n 1e400]").message,
            "invalid JSON at line 2, column 6: number overflow parsing '1e400'");
}

TEST(ParseJson, HugeIntegersBecomeFloats) {
  // nlohmann keeps integers beyond 64 bits as doubles; integer fields then reject them.
  Result<json> r = parseJson("123456789012345678901234567890");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->is_number_float());
}

TEST(ParseJson, RejectsDuplicateKeysWithTheirPointer) {
  const Problem p = parseProblem(R"({"a": [0, {"radius": 1, "r/~": 2, "r/~": 3}]})");
  EXPECT_EQ(p.pointer, "/a/1/r~1~0");
  EXPECT_EQ(p.message, "duplicate key \"r/~\" (each key may appear once)");
  EXPECT_EQ(parseProblem(R"({"x": 1, "x": 1})").pointer, "/x");
  // The same key in different objects is fine.
  EXPECT_TRUE(parseJson(R"({"a": {"x": 1}, "b": {"x": 1}, "x": [{"x": 1}, {"x": 2}]})").ok());
}

TEST(ParseJson, LimitsNesting) {
  const auto nested = [](int depth) {
    return std::string(static_cast<std::size_t>(depth), '[') +
           std::string(static_cast<std::size_t>(depth), ']');
  };
  EXPECT_TRUE(parseJson(nested(kMaxJsonDepth)).ok());
  const Problem p = parseProblem(nested(kMaxJsonDepth + 1));
  EXPECT_EQ(p.message, "nesting deeper than 64 arrays and objects");
  EXPECT_EQ(p.pointer.size(), 2u * kMaxJsonDepth);  // "/0" per level below the root
  // A hostile input fails fast rather than exhausting the stack.
  EXPECT_FALSE(parseJson(nested(1'000'000)).ok());
}

TEST(ParseJson, KeepsUnicode) {
  Result<json> r = parseJson(R"({"name": "caf\u00e9 \ud83d\ude00 \"q\""})");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->at("name").get<std::string>(), "caf\xc3\xa9 \xf0\x9f\x98\x80 \"q\"");
}

}  // namespace
}  // namespace glint::protocol
