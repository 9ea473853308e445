// Recipes and document files: round trip, building, and problems that point into the recipe.
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/protocol/codec.h"
#include "glint/protocol/document_file.h"

namespace glint::protocol {
namespace {

TEST(DocumentFile, EveryExampleRecipeRoundTripsAndBuilds) {
  for (const std::string& id : exampleIds()) {
    const ExampleRecipe recipe = *exampleRecipe(id);
    const nlohmann::json j = encodeRecipe(recipe);
    auto decoded = decodeRecipe(parseJson(j.dump()).value());
    ASSERT_TRUE(decoded.ok()) << id << ": " << decoded.error();
    EXPECT_TRUE(decoded.value() == recipe) << id;
    auto built = decodeDocumentFile(j);
    ASSERT_TRUE(built.ok()) << id << ": " << built.error();
    EXPECT_TRUE(built.value() == buildRecipe(recipe).value()) << id;
  }
}

TEST(DocumentFile, PlainDocumentsPassThrough) {
  const Document doc = makeDefaultDocument();
  auto decoded = decodeDocumentFile(encodeDocument(doc));
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  EXPECT_TRUE(decoded.value() == doc);
}

TEST(DocumentFile, ProblemsPointIntoTheRecipe) {
  nlohmann::json j = encodeRecipe(*exampleRecipe("fig9-smiley"));
  j["ops"][2]["radius"] = "wide";
  j["document"]["scene"]["mesh"] = 7;
  j["extra/field"] = true;
  auto r = decodeDocumentFile(j);
  ASSERT_FALSE(r.ok());
  std::set<std::string> pointers;
  for (const Problem& p : r.problems()) pointers.insert(p.pointer);
  EXPECT_TRUE(pointers.contains("/ops/2/radius"));
  EXPECT_TRUE(pointers.contains("/document/scene/mesh"));
  EXPECT_TRUE(pointers.contains("/extra~1field"));  // RFC 6901 escaping
}

TEST(DocumentFile, AnOpThatDoesNotApplyIsReportedAtItsIndex) {
  nlohmann::json j = encodeRecipe(*exampleRecipe("fig7-trefoil"));
  j["ops"][4]["config"] = 9;  // the recipe has three configurations
  auto r = decodeDocumentFile(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems()[0].pointer, "/ops/4/config");
}

TEST(DocumentFile, VersionIsChecked) {
  nlohmann::json j = encodeRecipe(*exampleRecipe("default"));
  j["v"] = 2;
  auto r = decodeDocumentFile(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems()[0].pointer, "/v");
  EXPECT_NE(r.problems()[0].message.find("unsupported protocol version 2"), std::string::npos);
  j.erase("v");
  EXPECT_EQ(decodeDocumentFile(j).problems()[0].pointer, "/v");
}

}  // namespace
}  // namespace glint::protocol
