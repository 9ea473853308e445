// Every example in docs/protocol.md decodes: blocks fenced as ```json op are decoded with
// decodeOp, blocks fenced as ```json document with decodeDocument (which also validates). Every
// op kind must have at least one example, so the specification cannot fall behind the code; and
// every op example applies to the document example.
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/core/ops.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/document_file.h"
#include "protocol_test_util.h"

namespace glint::protocol {
namespace {

struct Example {
  std::string tag;  ///< "op" or "document"
  int line = 0;     ///< line of the opening fence, for messages
  std::string text;
};

std::string readDoc() {
  const std::string path = std::string(GLINT_SOURCE_DIR) + "/docs/protocol.md";
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot open " << path;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The fenced blocks whose info string is "json op" or "json document".
std::vector<Example> examples(const std::string& markdown) {
  std::vector<Example> out;
  std::istringstream in(markdown);
  std::string line;
  int number = 0;
  Example* open = nullptr;
  bool inOtherFence = false;
  while (std::getline(in, line)) {
    ++number;
    if (open) {
      if (line.rfind("```", 0) == 0) {
        open = nullptr;
      } else {
        open->text += line + "\n";
      }
    } else if (inOtherFence) {
      // Inside another code block only a bare fence closes it; "```json op" there is content.
      if (line == "```") inOtherFence = false;
    } else if (line.rfind("```", 0) == 0) {
      const std::string info = line.substr(3);
      if (info == "json op" || info == "json document" || info == "json recipe") {
        out.push_back({info.substr(5), number, ""});
        open = &out.back();
      } else {
        inOtherFence = true;
      }
    }
  }
  EXPECT_EQ(open, nullptr) << "an example block is not closed";
  return out;
}

TEST(DocsExamples, EveryExampleDecodes) {
  const std::vector<Example> found = examples(readDoc());
  ASSERT_FALSE(found.empty());
  std::size_t documents = 0;
  std::size_t recipes = 0;
  std::set<std::string> kinds;
  for (const Example& e : found) {
    SCOPED_TRACE("docs/protocol.md:" + std::to_string(e.line) + " (```json " + e.tag + ")");
    Result<nlohmann::json> parsed = parseJson(e.text);
    ASSERT_TRUE(parsed.ok()) << parsed.error();
    if (e.tag == "document") {
      ++documents;
      Result<Document> doc = decodeDocument(parsed.value());
      EXPECT_TRUE(doc.ok()) << test::show(test::problemsOf(doc));
    } else if (e.tag == "recipe") {
      ++recipes;
      Result<Document> doc = decodeDocumentFile(parsed.value());  // decodes and applies the ops
      EXPECT_TRUE(doc.ok()) << test::show(test::problemsOf(doc));
    } else {
      Result<Op> op = decodeOp(parsed.value());
      EXPECT_TRUE(op.ok()) << test::show(test::problemsOf(op));
      if (op) kinds.insert(opKindName(op.value()));
    }
  }
  EXPECT_GE(documents, 1u) << "no ```json document example";
  EXPECT_GE(recipes, 1u) << "no ```json recipe example";

  std::vector<std::string> missing;
  const auto check = [&]<std::size_t... I>(std::index_sequence<I...>) {
    (
        [&] {
          const std::string name = opKindName(Op(std::in_place_index<I>));
          if (!kinds.contains(name)) missing.push_back(name);
        }(),
        ...);
  };
  check(std::make_index_sequence<std::variant_size_v<Op>>());
  EXPECT_TRUE(missing.empty()) << "op kinds without a ```json op example: " << [&] {
    std::string list;
    for (const std::string& m : missing) list += " " + m;
    return list;
  }();
}

// A client written from the docs alone tries the docs' ops on the docs' document: each op example
// applies to the (first) ```json document example, on its own.
TEST(DocsExamples, EveryOpExampleAppliesToTheDocumentTheDocsShow) {
  const std::vector<Example> found = examples(readDoc());
  std::optional<Document> shown;
  for (const Example& e : found)
    if (e.tag == "document" && !shown) shown = decodeDocument(parseJson(e.text).value()).value();
  ASSERT_TRUE(shown);
  std::size_t applied = 0;
  for (const Example& e : found) {
    if (e.tag != "op") continue;
    SCOPED_TRACE("docs/protocol.md:" + std::to_string(e.line) + " (```json op)");
    Result<Op> op = decodeOp(parseJson(e.text).value());
    ASSERT_TRUE(op.ok());
    Document doc = *shown;
    Result<AppliedOp> done = applyOp(doc, op.value());
    EXPECT_TRUE(done.ok()) << test::show(test::problemsOf(done));
    applied += done.ok();
  }
  EXPECT_GE(applied, 20u);
}

TEST(DocsExamples, ExtractorFindsOnlyTaggedBlocks) {
  const std::vector<Example> found = examples(
      "text\n```json op\n{\"a\": 1}\n```\n```json\n{\"b\": 2}\n```\n```\n```json op\n```\n"
      "```json document\n{}\n```\n");
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].tag, "op");
  EXPECT_EQ(found[0].line, 2);
  EXPECT_EQ(found[0].text, "{\"a\": 1}\n");
  EXPECT_EQ(found[1].tag, "document");
  EXPECT_EQ(found[1].text, "{}\n");
}

}  // namespace
}  // namespace glint::protocol
