#include <cmath>

#include <gtest/gtest.h>

#include "glint/core/examples.h"
#include "glint/core/validate.h"

namespace glint {
namespace {

bool hasProblemAt(const std::vector<Problem>& problems, const std::string& pointer) {
  for (const Problem& p : problems)
    if (p.pointer == pointer) return true;
  return false;
}

TEST(Validate, DefaultAndExamplesAreValid) {
  EXPECT_TRUE(validateDocument(makeDefaultDocument()).empty());
  for (const auto& id : exampleIds()) {
    auto doc = buildRecipe(*exampleRecipe(id));
    ASSERT_TRUE(doc.ok()) << id << ": " << doc.error();
    EXPECT_TRUE(validateDocument(doc.value()).empty()) << id;
  }
}

TEST(Validate, EveryProblemNamesItsPointer) {
  Document doc = makeDefaultDocument();
  Configuration second = doc.highlight.configs[0];
  doc.highlight.configs.push_back(second);  // duplicate key
  doc.highlight.configs[0].points[5].radius = -1;
  doc.highlight.configs[0].points[6].tangentLeft = NAN;
  doc.highlight.configs[1].intensity.at(3, 0) = -0.5f;
  doc.highlight.angles[3] = doc.highlight.angles[2];
  doc.highlight.selected = 4;
  doc.scene.lights.clear();
  doc.scene.camera.fovY = 0;
  doc.scene.mesh = "";
  doc.scene.diffuse.g = INFINITY;
  const auto problems = validateDocument(doc);
  for (const char* p :
       {"/highlight/configs/0/points/5/radius", "/highlight/configs/0/points/6/tangentLeft",
        "/highlight/configs/1/intensity", "/highlight/configs/1/key", "/highlight/angles/3",
        "/highlight/selected", "/scene/lights", "/scene/camera/fovY", "/scene/mesh",
        "/scene/diffuse/1"}) {
    EXPECT_TRUE(hasProblemAt(problems, p)) << p;
  }
  for (const Problem& p : problems) EXPECT_FALSE(p.message.empty());
}

TEST(Validate, PointCountMustMatchTheAngles) {
  Document doc = makeDefaultDocument();
  doc.highlight.configs[0].points.pop_back();
  EXPECT_TRUE(hasProblemAt(validateDocument(doc), "/highlight/configs/0/points"));
}

TEST(Validate, LayerSizeMustMatch) {
  Document doc = makeDefaultDocument();
  doc.highlight.configs[0].color = ColorLayer(64, 64, {1, 1, 1});
  EXPECT_TRUE(hasProblemAt(validateDocument(doc), "/highlight/configs/0/color"));
}

}  // namespace
}  // namespace glint
