#include <gtest/gtest.h>

#include "glint/core/evaluator.h"
#include "glint/core/examples.h"

namespace glint {
namespace {

TEST(Examples, AllBuildDeterministically) {
  for (const auto& id : exampleIds()) {
    auto recipe = exampleRecipe(id);
    ASSERT_TRUE(recipe.has_value()) << id;
    EXPECT_EQ(recipe->id, id);
    auto a = buildRecipe(*recipe);
    auto b = buildRecipe(*recipe);
    ASSERT_TRUE(a.ok()) << id << ": " << a.error();
    EXPECT_TRUE(a.value() == b.value()) << id;
    EXPECT_EQ(a->version, 0u);
    EXPECT_FALSE(a->description.empty());
  }
  EXPECT_FALSE(exampleRecipe("no-such-example").has_value());
}

TEST(Examples, Figure9SmileyIsInTheIntensityLayer) {
  auto doc = buildRecipe(*exampleRecipe("fig9-smiley"));
  ASSERT_TRUE(doc.ok());
  const IntensityLayer& l = doc->highlight.configs[0].intensity;
  EXPECT_GT(l.at(47, 80), 0.9f);   // an eye at (0.37, 0.63)
  EXPECT_EQ(l.at(64, 64), 0.f);    // the face between the eyes and the mouth is dark
  EXPECT_GT(l.at(64, 36), 0.9f);   // the bottom of the smile, 0.22 below the centre
  EXPECT_GT(l.at(115, 64), 0.9f);  // the face outline at radius 0.4
}

TEST(Examples, Figure8ShapesDifferBetweenNormalAndGrazing) {
  auto doc = buildRecipe(*exampleRecipe("fig8-dispersion"));
  ASSERT_TRUE(doc.ok());
  const Highlight& h = doc->highlight;
  // Normal incidence: a circle; grazing: a wide rectangle (longer along x than y).
  const double circleX = evaluateCurve(h.angles, h.configs[0].points, 0).radius;
  const double circleY = evaluateCurve(h.angles, h.configs[0].points, kPi / 2).radius;
  EXPECT_NEAR(circleX, circleY, 0.01);
  const double rectX = evaluateCurve(h.angles, h.configs[1].points, 0).radius;
  const double rectY = evaluateCurve(h.angles, h.configs[1].points, kPi / 2).radius;
  EXPECT_NEAR(rectX, 0.42, 0.03);
  EXPECT_NEAR(rectY, 0.2, 0.03);
  EXPECT_EQ(h.configs[1].parameterisation, Parameterisation::Cartesian);
}

TEST(Examples, Figure10SharesOneIntensityLayer) {
  auto doc = buildRecipe(*exampleRecipe("fig10-colours"));
  ASSERT_TRUE(doc.ok());
  const auto& c = doc->highlight.configs;
  EXPECT_EQ(c[0].intensity, c[1].intensity);
  EXPECT_EQ(c[1].intensity, c[2].intensity);
  EXPECT_FALSE(c[0].color == c[1].color);
}

}  // namespace
}  // namespace glint
