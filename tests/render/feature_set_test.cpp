// The feature set is a pure value: computed from documents, canonical; its program (the shader
// variant) is one key per program text, and every valid feature set has one that the variant
// tests compile.
#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "glint/core/examples.h"
#include "glint/core/memory.h"
#include "glint/renderer/feature_set.h"
#include "glint/renderer/gpu_data.h"
#include "glint/renderer/program_source.h"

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

// Issue 18: with described layers evaluated from their parameters (the renderer's default), a
// layer that is only gradients over a fill is not textured; fig10's painted colour still is.
TEST(FeatureSet, DescribedLayersAreNotTextured) {
  RenderKnobs knobs;
  knobs.describedLayers = true;
  const FeatureSet fig8 = featuresOf(example("fig8-dispersion"), knobs);
  EXPECT_TRUE(fig8.describedLayers);
  EXPECT_FALSE(fig8.colorTextured);
  EXPECT_FALSE(fig8.intensityTextured);
  const FeatureSet fig10 = featuresOf(example("fig10-colours"), knobs);
  EXPECT_TRUE(fig10.describedLayers);
  EXPECT_TRUE(fig10.colorTextured);
  EXPECT_FALSE(fig10.intensityTextured);
  const FeatureSet fig9 = featuresOf(example("fig9-smiley"), knobs);
  EXPECT_FALSE(fig9.describedLayers);
  EXPECT_TRUE(fig9.intensityTextured);
  // The vector path has programs of its own, and a lookup (the layer-space point it needs).
  const ShaderVariant v = variantOf(fig8);
  EXPECT_TRUE(v.describedLayers);
  EXPECT_EQ(v.lookup, LayerLookup::Cartesian);
  EXPECT_NE(shaderDefines(v).find("#define GLINT_DESCRIBED_LAYERS 1"), std::string::npos);
  EXPECT_NE(cacheKey(v), cacheKey(variantOf(featuresOf(example("fig8-dispersion"), {}))));
  EXPECT_NE(std::find(enumerateShaderVariants().begin(), enumerateShaderVariants().end(), v),
            enumerateShaderVariants().end());
  // Without the knob (a shader export ships texels): every layer that is not uniform is textured.
  const FeatureSet texels = featuresOf(example("fig8-dispersion"), {});
  EXPECT_FALSE(texels.describedLayers);
  EXPECT_TRUE(texels.colorTextured && texels.intensityTextured);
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
  EXPECT_EQ(
      cacheKey(variantOf(featuresOf(example("default"), {ViewCode::Prepass, CurveCode::Exact}))),
      cacheKey(variantOf(featuresOf(doc, {ViewCode::Prepass, CurveCode::Exact}))));
  // Shading from surfaces is a program of its own for the model view and its prepass, and means
  // nothing to the views that draw no lit mesh.
  for (ViewCode view : {ViewCode::Model, ViewCode::Prepass}) {
    FeatureSet mesh = featuresOf(doc, {view, CurveCode::Exact});
    FeatureSet surfaces = mesh;
    surfaces.fromSurfaces = true;
    ASSERT_TRUE(isValid(surfaces));
    EXPECT_NE(cacheKey(variantOf(surfaces)), cacheKey(variantOf(mesh)));
    EXPECT_NE(cacheKey(variantOf(surfaces)).find("/s1"), std::string::npos);
    EXPECT_NE(shaderDefines(variantOf(surfaces)).find("#define GLINT_FROM_SURFACES 1"),
              std::string::npos);
    EXPECT_EQ(programSource(variantOf(surfaces)).vertexPath, "shaders/plane.vert");
    EXPECT_EQ(programSource(variantOf(mesh)).vertexPath, "shaders/mesh.vert");
  }
  for (ViewCode view : {ViewCode::Plane, ViewCode::GBuffer, ViewCode::Baseline}) {
    FeatureSet f = featuresOf(doc, {view, CurveCode::Exact});
    f.fromSurfaces = true;
    EXPECT_FALSE(canonical(f).fromSurfaces);
  }
  // Different sliders, same structure: the same key.
  Document moved = doc;
  moved.scene.lights[0].direction = {1, 2, 3};
  moved.scene.diffuse = {0.5, 0.1, 0.1};
  moved.highlight.configs[0].points[3].radius = 0.4;
  EXPECT_EQ(describe(featuresOf(moved, {})), describe(featuresOf(doc, {})));
}

TEST(FeatureSet, VariantKeysAreUniqueAndDefinesDiffer) {
  std::set<std::string> keys, defines;
  const std::vector<ShaderVariant> all = enumerateShaderVariants();
  for (const ShaderVariant& v : all) {
    keys.insert(cacheKey(v));
    defines.insert(shaderDefines(v));
  }
  EXPECT_GT(all.size(), 100u);
  EXPECT_EQ(keys.size(), all.size());     // one key per distinct variant
  EXPECT_EQ(defines.size(), all.size());  // and one program text per key
}

// Counts and masks are uniforms: documents that differ only in them share a program.
TEST(FeatureSet, CountsAndMasksShareAProgram) {
  FeatureSet a;
  a.blend = BlendCode::General;
  a.configCount = 2;
  a.cartesianMask = 1;
  a.colorTextured = true;
  a.lightCount = 2;
  FeatureSet b = a;
  b.configCount = 16;
  b.cartesianMask = 0x5a5a;
  b.lightCount = kMaxLights;
  ASSERT_TRUE(isValid(a) && isValid(b));
  EXPECT_NE(describe(a), describe(b));
  EXPECT_EQ(variantOf(a), variantOf(b));
  EXPECT_EQ(variantOf(a).lookup, LayerLookup::Mixed);
  // All polar, all Cartesian and untextured are code paths of their own.
  b.cartesianMask = 0;
  EXPECT_EQ(variantOf(b).lookup, LayerLookup::Polar);
  b.cartesianMask = 0xffff;
  EXPECT_EQ(variantOf(b).lookup, LayerLookup::Cartesian);
  b.colorTextured = false;
  EXPECT_EQ(variantOf(b).lookup, LayerLookup::None);
  // One light is a constant; more are a count.
  b.lightCount = 1;
  EXPECT_FALSE(variantOf(b).severalLights);
  EXPECT_NE(shaderDefines(variantOf(a)).find("#define GLINT_CONFIG_COUNT uConfigCount"),
            std::string::npos);
}

// Every valid feature set the protocol allows (every configuration count from 1 to
// kMaxConfigurations with every Cartesian mask, 1 to kMaxLights lights, every other axis) has its
// program among the enumerated variants, which the render tests compile: no document can need a
// program that was never compiled in a test.
TEST(FeatureSet, EveryValidFeatureSetHasAnEnumeratedProgram) {
  const std::vector<ShaderVariant> all = enumerateShaderVariants();
  auto enumerated = [&](const FeatureSet& f) {
    return std::find(all.begin(), all.end(), variantOf(f)) != all.end();
  };
  const ViewCode views[] = {ViewCode::Model, ViewCode::Plane, ViewCode::GBuffer, ViewCode::Baseline,
                            ViewCode::Prepass};
  const BlendCode blends[] = {BlendCode::Single, BlendCode::Canonical, BlendCode::General};
  std::mt19937 rng(1121);
  long checked = 0;
  // (1) Every count with every mask, the other axes drawn at random.
  for (int configs = 1; configs <= kMaxConfigurations; ++configs)
    for (std::uint32_t mask = 0; mask < (1u << configs); ++mask) {
      FeatureSet f;
      f.view = views[rng() % 5];
      f.blend = configs == 1                ? BlendCode::Single
                : configs == 3 && rng() % 2 ? BlendCode::Canonical
                                            : BlendCode::General;
      f.curve = rng() % 2 ? CurveCode::Exact : CurveCode::Lut;
      f.configCount = configs;
      f.cartesianMask = mask;
      f.colorTextured = rng() % 2;
      f.intensityTextured = rng() % 2;
      f.describedLayers = rng() % 2;
      f.diffuse = rng() % 2;
      f.lightCount = 1 + static_cast<int>(rng() % kMaxLights);
      f.uniformAngles = rng() % 2;
      f.fromSurfaces = rng() % 2;
      f = canonical(f);
      ASSERT_TRUE(isValid(f)) << describe(f);
      ASSERT_TRUE(enumerated(f)) << describe(f);
      ++checked;
    }
  // (2) Every other axis exhaustively, each light count, with counts and masks drawn at random.
  for (ViewCode view : views)
    for (BlendCode blend : blends)
      for (CurveCode curve : {CurveCode::Exact, CurveCode::Lut})
        for (int textured = 0; textured < 8; ++textured)
          for (bool diffuse : {true, false})
            for (int lights = 1; lights <= kMaxLights; ++lights)
              for (bool uniformAngles : {true, false})
                for (int draw = 0; draw < 8; ++draw) {
                  FeatureSet f;
                  f.view = view;
                  f.blend = blend;
                  f.curve = curve;
                  f.configCount = blend == BlendCode::Single ? 1
                                  : blend == BlendCode::Canonical
                                      ? 3
                                      : 2 + static_cast<int>(rng() % 15);
                  f.cartesianMask = static_cast<std::uint32_t>(rng()) & ((1u << f.configCount) - 1);
                  f.colorTextured = textured & 1;
                  f.intensityTextured = textured & 2;
                  f.describedLayers = textured & 4;
                  f.diffuse = diffuse;
                  f.lightCount = lights;
                  f.uniformAngles = uniformAngles;
                  f.fromSurfaces = draw % 2;
                  f = canonical(f);
                  ASSERT_TRUE(isValid(f)) << describe(f);
                  ASSERT_TRUE(enumerated(f)) << describe(f);
                  ++checked;
                }
  EXPECT_GT(checked, 192509);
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

// Issue 18: fig10's described layers go to the parameter buffer, its one painted colour layer to
// the texture's only slice; the uniforms say where each layer comes from.
TEST(GpuData, DescribedLayersAreParametersAndOnlyPaintedOnesTakeASlice) {
  const Document fig10 = buildRecipe(*exampleRecipe("fig10-colours")).value();
  const GpuHighlight g = packHighlight(fig10.highlight, 0);
  EXPECT_EQ(g.layerStorage.sliceCount(), 1);
  EXPECT_EQ(g.layerStorage.channels, LayerChannels::Color);
  EXPECT_EQ(g.storedLayers.size(), g.layerStorage.sliceBytes());
  EXPECT_EQ(g.layerParameters, encodeLayerParameters(fig10.highlight, g.layerStorage));
  EXPECT_EQ(g.layerParameters.size() * sizeof(float), gpuMemory(fig10.highlight).parameterBytes);
  ASSERT_EQ(g.layerSources.size(), 3u);
  // Configurations 0 and 1: colour and intensity described, no slice.
  EXPECT_EQ(g.layerSources[0].x, -1);
  EXPECT_EQ(g.layerSources[0].y, 0);  // the angular gradient's first vec4
  EXPECT_GE(g.layerSources[0].z, 0);
  EXPECT_EQ(g.layerSources[0].w, 1 + 8 * 1);
  EXPECT_EQ(g.layerSources[1].x, -1);
  // Configuration 2: its painted colour from slice 0, its intensity described.
  EXPECT_EQ(g.layerSources[2].x, 0);
  EXPECT_EQ(g.layerSources[2].y, -1);
  EXPECT_GE(g.layerSources[2].z, 0);
  EXPECT_EQ(g.layerSources[2].w, 8);
  // A described layer's constant is its fill.
  EXPECT_EQ(g.constantLayers[0], glm::vec4(1, 1, 1, 1));
  // The program's uniforms carry them, for the vector path only.
  RenderKnobs knobs;
  knobs.describedLayers = true;
  const FeatureSet f = featuresOf(fig10, knobs);
  bool found = false;
  for (const UniformValue& u : documentUniforms(g, f, fig10.scene))
    if (u.name == "uLayerSource[2]") {
      found = true;
      EXPECT_EQ(u.values,
                (std::vector<double>{0, -1, static_cast<double>(g.layerSources[2].z), 8}));
    }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace glint::renderer

#include "glint/core/evaluator.h"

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

// Issue 18: the layer layout is chosen once per set of layers. A copy of a document (a light,
// camera or curve change) shares every layer, and its packing reuses the stored layers as they
// are; a painted layer no longer shares, and is chosen again.
TEST(GpuData, UnchangedLayersReuseTheirStoredLayout) {
  const Document fig7 = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  const GpuHighlight first = packHighlight(fig7.highlight, 0);
  Document moved = fig7;
  moved.scene.lights[0].direction = {1, 0, 1};
  moved.highlight.configs[0].points[3].radius += 0.01;
  ASSERT_TRUE(layersShared(fig7.highlight, moved.highlight));
  const GpuHighlight reused = packHighlight(moved.highlight, 0, {}, &first);
  EXPECT_EQ(reused.layerStorage, first.layerStorage);
  EXPECT_EQ(reused.storedLayers, first.storedLayers);
  EXPECT_NE(reused.curveValues, first.curveValues);  // the rest is packed anew
  Document painted = fig7;
  BrushStrokeOp brush;
  brush.config = 1;
  brush.points = {{0.4, 0.4}};
  ASSERT_TRUE(applyOp(painted, brush).ok());
  EXPECT_FALSE(layersShared(fig7.highlight, painted.highlight));
  EXPECT_NE(packHighlight(painted.highlight, 0).layerStorage, first.layerStorage);
}

}  // namespace
}  // namespace glint::renderer
