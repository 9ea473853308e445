// The feature set is a pure value: computed from documents, canonical, one key per program.
#include <set>

#include <gtest/gtest.h>

#include "glint/core/examples.h"
#include "glint/renderer/feature_set.h"

namespace glint::renderer {
namespace {

Document example(const std::string& id) {
  return buildRecipe(*exampleRecipe(id)).value();
}

TEST(FeatureSet, ExamplesGetOnlyWhatTheyUse) {
  const FeatureSet def = featuresOf(example("default"), {});
  EXPECT_EQ(def.blend, BlendCode::Single);
  EXPECT_EQ(def.configCount, 1);
  EXPECT_FALSE(def.colorTextured);  // white everywhere: no colour fetch
  EXPECT_TRUE(def.intensityTextured);
  const FeatureSet fig7 = featuresOf(example("fig7-trefoil"), {});
  EXPECT_EQ(fig7.blend, BlendCode::Canonical);
  EXPECT_EQ(fig7.cartesianMask, 0u);
  const FeatureSet fig8 = featuresOf(example("fig8-dispersion"), {});
  EXPECT_EQ(fig8.cartesianMask, 7u);
  Document general = example("fig7-trefoil");
  general.highlight.configs[1].key = {0.7, 0, 0.7};
  EXPECT_EQ(featuresOf(general, {}).blend, BlendCode::General);
}

TEST(FeatureSet, ViewsDropWhatTheyDoNotDraw) {
  const Document doc = example("fig7-trefoil");
  const FeatureSet g = featuresOf(doc, {ViewCode::GBuffer, CurveCode::Lut});
  EXPECT_EQ(g, canonical(FeatureSet{ViewCode::GBuffer}));
  const FeatureSet p = featuresOf(doc, {ViewCode::Plane, CurveCode::Exact});
  EXPECT_FALSE(p.diffuse);
  EXPECT_EQ(p.lightCount, 1);
  // The prepass keeps only its diffuse term and the lights: every document of one light count
  // and diffuse switch shares it.
  Document twoLights = doc;
  twoLights.scene.lights.push_back(twoLights.scene.lights[0]);
  const FeatureSet pre = featuresOf(twoLights, {ViewCode::Prepass, CurveCode::Lut});
  FeatureSet expected{ViewCode::Prepass};
  expected.lightCount = 2;
  EXPECT_EQ(pre, expected);
  Document dark = example("default");
  dark.scene.diffuse = {0, 0, 0};
  EXPECT_FALSE(featuresOf(dark, {ViewCode::Prepass, CurveCode::Exact}).diffuse);
  EXPECT_EQ(cacheKey(featuresOf(example("default"), {ViewCode::Prepass, CurveCode::Exact})),
            cacheKey(featuresOf(doc, {ViewCode::Prepass, CurveCode::Exact})));
  // Different sliders, same structure: the same key.
  Document moved = doc;
  moved.scene.lights[0].direction = {1, 2, 3};
  moved.scene.diffuse = {0.5, 0.1, 0.1};
  moved.highlight.configs[0].points[3].radius = 0.4;
  EXPECT_EQ(cacheKey(featuresOf(moved, {})), cacheKey(featuresOf(doc, {})));
}

TEST(FeatureSet, KeysAreUniquePerCanonicalSetAndDefinesDiffer) {
  std::set<std::string> keys, defines;
  const std::vector<FeatureSet> all = enumerateFeatureSets();
  for (const FeatureSet& f : all) {
    EXPECT_TRUE(isValid(f)) << cacheKey(f);
    EXPECT_EQ(canonical(f), f) << cacheKey(f);
    keys.insert(cacheKey(f));
    defines.insert(shaderDefines(f));
  }
  EXPECT_GT(all.size(), 100u);
  EXPECT_EQ(keys.size(), all.size());     // one key per distinct set
  EXPECT_EQ(defines.size(), all.size());  // and one program text per key
}

TEST(FeatureSet, InvalidSetsAreRejected) {
  FeatureSet f;
  f.blend = BlendCode::Canonical;
  f.configCount = 2;
  EXPECT_FALSE(isValid(f));
  f.configCount = 3;
  f.cartesianMask = 8;  // bit beyond the configurations
  EXPECT_FALSE(isValid(f));
  f.cartesianMask = 0;
  f.lightCount = 0;
  EXPECT_FALSE(isValid(f));
}

}  // namespace
}  // namespace glint::renderer

#include "glint/core/evaluator.h"
#include "glint/renderer/gpu_data.h"

namespace glint::renderer {
namespace {

TEST(GpuData, PacksTheCurveAndBoundsItFromAbove) {
  for (const std::string& id : exampleIds()) {
    const Document doc = example(id);
    const GpuHighlight g = packHighlight(doc.highlight, 0);
    const int n = static_cast<int>(doc.highlight.angles.size());
    const int k = static_cast<int>(doc.highlight.configs.size());
    ASSERT_EQ(g.curveValues.size(), static_cast<std::size_t>(n * (k + 1) * 4));
    EXPECT_FLOAT_EQ(g.curveValues[4],
                    static_cast<float>(doc.highlight.configs[0].points[1].radius));
    EXPECT_FLOAT_EQ(g.curveValues[static_cast<std::size_t>(n * k * 4 + 4)],
                    static_cast<float>(doc.highlight.angles[1]));
    EXPECT_EQ(g.layerTexels.size(), static_cast<std::size_t>(128 * 128 * 4 * k));
    // The bound is above every configuration's curve at every angle.
    for (const Configuration& c : doc.highlight.configs)
      for (int i = 0; i < 5000; ++i) {
        const double theta = kTwoPi * i / 5000;
        EXPECT_LE(evaluateCurve(doc.highlight.angles, c.points, theta).radius, g.maxCurveRadius)
            << id;
      }
  }
}

}  // namespace
}  // namespace glint::renderer
