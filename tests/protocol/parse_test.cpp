#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"

namespace glint::protocol {
namespace {

using nlohmann::json;

Problem parseProblem(std::string_view text, std::size_t maxValues = SIZE_MAX) {
  Result<json> r = parseJson(text, maxValues);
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

/// True when `text` is well-formed UTF-8 (what nlohmann's dump needs of every string).
bool wellFormedUtf8(const std::string& text) {
  try {
    (void)json(text).dump();
    return true;
  } catch (const json::type_error&) {
    return false;
  }
}

TEST(ParseJson, ErrorMessagesAreValidUtf8EvenWhenTheInputBreaksACharacter) {
  // nlohmann quotes the bytes it read up to the error: for "é" (c3 a9) that is c3 alone. The
  // server dumps the message into its error reply, and a dump of invalid UTF-8 throws.
  for (const char* text : {"\xc3\xa9", "{\"t\":1\xc3\xa9}", "[\xe2\x82\xac]", "\xf0\x9f\x98\x80",
                           "{\"a\": \"\xff\"}", "\xff\xfe", "{\"\xc3\"}", "[1, 2\xc3"}) {
    const Problem p = parseProblem(text);
    EXPECT_EQ(p.pointer, "") << text;
    EXPECT_EQ(p.message.rfind("invalid JSON at line 1, column ", 0), 0u) << p.message;
    EXPECT_TRUE(wellFormedUtf8(p.message)) << "not UTF-8: " << p.message;
  }
}

TEST(ParseJson, NamesAnInvalidUtf8ByteAndWhereItIs) {
  EXPECT_EQ(parseProblem("{\"a\":\n \"x\xff\"}").message,
            "invalid JSON at line 2, column 4: invalid UTF-8 (byte 0xFF); JSON text must be "
            "UTF-8");
  EXPECT_EQ(parseProblem("[\"\xc3(\"]").message,
            "invalid JSON at line 1, column 3: invalid UTF-8 (byte 0xC3); JSON text must be "
            "UTF-8");
  // Overlong forms and UTF-16 surrogates are not UTF-8 either.
  EXPECT_NE(parseProblem("\"\xc0\xaf\"").message.find("byte 0xC0"), std::string::npos);
  EXPECT_NE(parseProblem("\"\xed\xa0\x80\"").message.find("byte 0xED"), std::string::npos);
  // A quoted valid character stays as it is.
  EXPECT_NE(parseProblem("[\"é\"x]").message.find("last read: '\"é\"x'"), std::string::npos);
}

TEST(DumpJson, NeverThrowsAndReplacesInvalidUtf8) {
  const json j = {{"message", std::string("half a character: \xc3")}};
  EXPECT_THROW((void)j.dump(), json::type_error);
  const std::string text = dumpJson(j);
  EXPECT_EQ(text, "{\"message\":\"half a character: \xef\xbf\xbd\"}");
  EXPECT_EQ(dumpJson(json{{"a", 1}, {"b", "é"}}), R"({"a":1,"b":"é"})");
}

// Long strings that need no escape (base64 texels) are copied as they are; the text is still
// byte for byte nlohmann's own, around them and for long strings that do need escapes.
TEST(DumpJson, LongStringsGiveNlohmannsTextExactly) {
  std::string base64;
  for (int i = 0; i < 20000; ++i) base64 += "ABCDabcd0123+/="[i % 15];
  std::string escaped = base64;
  escaped[100] = '"';
  escaped[5000] = '\\';
  escaped[9000] = '\n';
  std::string unicode = base64 + "é";
  const json j = {{"op", {{"kind", "set-layer"}, {"pixels", base64}, {"width", 1024}}},
                  {"effect", json::array({base64, 1.5, nullptr, escaped})},
                  {"name", "short é \"quoted\""},
                  {"other", unicode},
                  {"nested", {{"a", {{"b", json::array({base64})}}}}}};
  EXPECT_EQ(dumpJson(j), j.dump());
  EXPECT_EQ(dumpJson(json(base64)), json(base64).dump());
  // A long string that is not UTF-8 is repaired, as before.
  std::string broken = base64 + "\xc3";
  EXPECT_EQ(dumpJson(json{{"s", broken}}), "{\"s\":\"" + base64 + "\xef\xbf\xbd\"}");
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

TEST(ParseJson, StopsAtItsValueBudget) {
  // Two values per point plus the point's array, plus the outer array: 3 points are 10 values.
  const std::string stroke = "[[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]";
  EXPECT_TRUE(parseJson(stroke, 10).ok());
  const Problem p = parseProblem(std::string_view(stroke), 9);
  EXPECT_EQ(p.pointer, "");  // the stroke (3 members so far), not its last point (1)
  EXPECT_EQ(p.message.rfind("more than 9 JSON values", 0), 0u) << p.message;
  EXPECT_EQ(parseProblem(R"({"a": {"b": [1, 2, 3]}})", 4).pointer, "/a/b");
  // The tree read so far comes back when asked for, and only for this problem.
  json partial;
  const std::string op = R"({"seq": 7, "op": {"points": [[1, 2], [3, 4], [5, 6]]}})";
  Result<json> cut = parseJson(op, 8, &partial);
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(cut.problems().front().pointer, "/op/points");
  EXPECT_EQ(partial.at("seq"), 7);
  json untouched = 5;
  EXPECT_FALSE(parseJson("[1,", SIZE_MAX, &untouched).ok());
  EXPECT_EQ(untouched, 5);
}

TEST(ParseJson, KeepsUnicode) {
  Result<json> r = parseJson(R"({"name": "caf\u00e9 \ud83d\ude00 \"q\""})");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->at("name").get<std::string>(), "caf\xc3\xa9 \xf0\x9f\x98\x80 \"q\"");
}

}  // namespace
}  // namespace glint::protocol
