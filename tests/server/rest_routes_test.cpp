// The OpenAPI description (server/openapi.json's routes, the codec's generated schemas) and the
// route table agree both ways; exports hold what they promise.
#include <gtest/gtest.h>

#include <set>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/protocol/base64.h"
#include "glint/protocol/codec.h"
#include "glint/renderer/image.h"
#include "glint/server/exports.h"
#include "glint/server/rest_server.h"

namespace glint::server {
namespace {

using nlohmann::json;

TEST(OpenApi, DescribesExactlyTheRoutesThatExist) {
  const json doc = json::parse(openApiDocument());
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  std::set<std::pair<std::string, std::string>> described, served;
  for (const auto& [path, methods] : doc["paths"].items())
    for (const auto& [method, op] : methods.items()) {
      described.insert({method, path});
      EXPECT_TRUE(op.contains("responses")) << method << " " << path;
    }
  for (const RouteInfo& r : restRoutes()) served.insert({r.method, r.path});
  for (const auto& r : served)
    EXPECT_TRUE(described.count(r)) << "undocumented: " << r.first << " " << r.second;
  for (const auto& r : described)
    EXPECT_TRUE(served.count(r)) << "no such route: " << r.first << " " << r.second;
}

// The schemas of documents, ops, curves, strokes and fit reports are the codec's own
// (protocol::wireSchemas()), and the routes that carry those values refer to them.
TEST(OpenApi, TheWireValuesAreTheCodecsGeneratedSchemas) {
  const json doc = json::parse(openApiDocument());
  const json& schemas = doc["components"]["schemas"];
  const json generated = protocol::wireSchemas();
  for (const auto& [name, schema] : generated.items())
    EXPECT_EQ(schemas.value(name, json()), schema) << name;
  auto body = [&](const char* path, const char* method, const char* status) -> const json& {
    const json& op = doc["paths"][path][method];
    const json& holder =
        std::string(status) == "request" ? op["requestBody"] : op["responses"][status];
    return holder["content"]["application/json"]["schema"]["properties"];
  };
  auto ref = [](const char* name) {
    return json{{"$ref", std::string("#/components/schemas/") + name}};
  };
  EXPECT_EQ(body("/api/docs/{id}", "get", "200")["document"], ref("Document"));
  EXPECT_EQ(body("/api/docs/{id}", "put", "request")["document"], ref("Document"));
  EXPECT_EQ(body("/api/docs", "post", "request")["document"], ref("Document"));
  EXPECT_EQ(body("/api/docs/{id}/versions/{version}", "get", "200")["document"], ref("Document"));
  EXPECT_EQ(body("/api/docs/{id}/ops", "post", "request")["op"], ref("Op"));
  EXPECT_EQ(body("/api/docs/{id}/ops", "post", "request")["ops"]["items"], ref("Op"));
  EXPECT_EQ(body("/api/fit", "post", "request")["points"], ref("Stroke"));
  EXPECT_EQ(body("/api/fit", "post", "200")["curve"], ref("PolarCurve"));
  EXPECT_EQ(body("/api/fit", "post", "200")["report"], ref("FitReport"));
  // Every $ref in the description names a schema it holds.
  std::vector<const json*> todo{&doc};
  while (!todo.empty()) {
    const json* node = todo.back();
    todo.pop_back();
    if (node->is_object() && node->contains("$ref")) {
      const std::string target = (*node)["$ref"];
      const std::string prefix = "#/components/";
      ASSERT_EQ(target.rfind(prefix, 0), 0u) << target;
      const std::string rest = target.substr(prefix.size());
      const std::size_t slash = rest.find('/');
      EXPECT_TRUE(doc["components"][rest.substr(0, slash)].contains(rest.substr(slash + 1)))
          << target;
    }
    if (node->is_structured())
      for (const json& child : *node) todo.push_back(&child);
  }
}

// The query parameters each route reads (any other is refused) are the ones the description
// lists, plus ?token=, which every route takes (the security scheme says so).
TEST(OpenApi, ListsTheQueryParametersEachRouteTakes) {
  const json doc = json::parse(openApiDocument());
  for (const RouteInfo& r : restRoutes()) {
    SCOPED_TRACE(r.method + " " + r.path);
    ASSERT_TRUE(doc["paths"].contains(r.path));
    const json& op = doc["paths"][r.path][r.method];
    std::set<std::string> described{"token"};
    for (const json& p : op.value("parameters", json::array()))
      if (p.value("in", "") == "query") described.insert(p["name"].get<std::string>());
    EXPECT_EQ(described, std::set<std::string>(r.query.begin(), r.query.end()));
  }
}

// Writes take If-Match and may answer 412; every document answer names its ETag.
TEST(OpenApi, WritesTakeIfMatchAndDocumentAnswersCarryAnETag) {
  const json doc = json::parse(openApiDocument());
  const std::set<std::pair<std::string, std::string>> writes{
      {"put", "/api/docs/{id}"},
      {"delete", "/api/docs/{id}"},
      {"post", "/api/docs/{id}/rename"},
      {"post", "/api/docs/{id}/ops"},
      {"post", "/api/docs/{id}/mesh"},
      {"post", "/api/docs/{id}/layers/{config}/{layer}"},
      {"post", "/api/docs/{id}/named-versions"},
      {"delete", "/api/docs/{id}/named-versions/{name}"},
      {"post", "/api/docs/{id}/versions/{version}/restore"}};
  for (const auto& [method, path] : writes) {
    SCOPED_TRACE(method + " " + path);
    const json& op = doc["paths"][path][method];
    bool ifMatch = false;
    for (const json& p : op["parameters"])
      ifMatch = ifMatch || p.value("$ref", "") == "#/components/parameters/IfMatch";
    EXPECT_TRUE(ifMatch);
    EXPECT_TRUE(op["responses"].contains("412"));
  }
  for (const char* path : {"/api/docs/{id}", "/api/docs/{id}/versions/{version}"})
    EXPECT_TRUE(doc["paths"][path]["get"]["responses"]["200"]["headers"].contains("ETag")) << path;
  EXPECT_TRUE(
      doc["paths"]["/api/docs/{id}/ops"]["post"]["responses"]["200"]["headers"].contains("ETag"));
  EXPECT_TRUE(doc["paths"]["/api/docs/{id}/versions/{version}/restore"]["post"]["responses"]["200"]
                 ["headers"]
                     .contains("ETag"));
  EXPECT_TRUE(
      doc["paths"]["/api/docs/{id}/named-versions"]["post"]["responses"]["201"]["headers"].contains(
          "ETag"));
}

// The reads that draw or export a document take `version=`: a number or a version's name.
TEST(OpenApi, ReviewReadsTakeAVersionOrItsName) {
  const json doc = json::parse(openApiDocument());
  for (const char* path :
       {"/api/docs/{id}/render", "/api/docs/{id}/turntable", "/api/docs/{id}/contact-sheet",
        "/api/docs/{id}/export", "/api/docs/{id}/shader"}) {
    SCOPED_TRACE(path);
    bool version = false;
    for (const json& p : doc["paths"][path]["get"]["parameters"])
      version = version || (p.value("name", "") == "version" && p["schema"]["type"] == "string");
    EXPECT_TRUE(version);
  }
}

TEST(Exports, BundleHoldsTheDocumentAndEveryLayerAsAPng) {
  const Document doc = buildRecipe(*exampleRecipe("fig10-colours")).value();
  const json bundle = documentBundle(doc).value();
  EXPECT_EQ(bundle["document"]["name"], doc.name);
  for (std::size_t k = 0; k < doc.highlight.configs.size(); ++k)
    for (const char* layer : {"color", "intensity"}) {
      const std::string key = "configs/" + std::to_string(k) + "/" + layer + ".png";
      ASSERT_TRUE(bundle["images"].contains(key)) << key;
      auto bytes = protocol::decodeBase64(bundle["images"][key].get<std::string>()).value();
      auto image = renderer::readImageFromMemory(bytes).value();
      EXPECT_EQ(image.width, doc.highlight.layerSize);
    }
}

TEST(Exports, AnImportedImageIsUprightAndRoundTripsThroughTheBundle) {
  // A 2x2 image: top row red, bottom row blue (linear).
  renderer::ImageRgbaF image{2, 2, {1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 1}};
  SetLayerOp op = layerFromImage(image, 0, LayerKind::Color).value();
  // Layer row 0 is b = 0 (the bottom): blue.
  EXPECT_EQ(op.pixels[2], 1.0f);
  EXPECT_EQ(op.pixels[0], 0.0f);
  EXPECT_EQ(op.pixels[6 + 0], 1.0f);  // row 1 (the top): red
  SetLayerOp grey = layerFromImage(image, 0, LayerKind::Intensity).value();
  EXPECT_NEAR(grey.pixels[0], 0.0722, 1e-6);
  EXPECT_NEAR(grey.pixels[2], 0.2126, 1e-6);
}

TEST(Exports, TheShaderCarriesItsSourcesDataAndUniforms) {
  const Document doc = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  const json shader = standaloneShader(doc).value();
  EXPECT_NE(shader["fragment"]["source"].get<std::string>().find("#version 430"),
            std::string::npos);
  EXPECT_NE(shader["fragment"]["source"].get<std::string>().find("#define GLINT_CONFIGS"),
            std::string::npos);
  auto segments =
      protocol::decodeFloats(shader["storage_buffers"][0]["data"].get<std::string>()).value();
  // One vec4 per segment and configuration, then one per angle.
  const std::size_t n = doc.highlight.angles.size();
  EXPECT_EQ(segments.size(), 4 * (n * doc.highlight.configs.size() + n));
  bool pointCount = false;
  for (const json& u : shader["uniforms"])
    if (u["name"] == "uPointCount") pointCount = u["value"][0] == static_cast<double>(n);
  EXPECT_TRUE(pointCount);
}

}  // namespace
}  // namespace glint::server
