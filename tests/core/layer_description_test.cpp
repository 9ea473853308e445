// A layer's vector description (gradient.h, layer_description.h): whenever a layer carries one,
// its texels are exactly the description rasterised; which ops keep, extend or drop it; undo and
// effects bring it back; the limits.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/layer_description.h"
#include "glint/core/layer_storage.h"
#include "glint/core/memory.h"
#include "glint/core/ops.h"
#include "glint/core/validate.h"

namespace glint {
namespace {

Document example(const char* id) {
  return buildRecipe(*exampleRecipe(id)).value();
}

// The invariant, for every layer of a document that has a description.
void expectDescriptionsExact(const Document& doc) {
  for (const Configuration& c : doc.highlight.configs) {
    if (const ColorDescription* d = c.color.description()) {
      const ColorLayer raster = rasterise(*d, doc.highlight.layerSize);
      EXPECT_TRUE(std::equal(raster.texels().begin(), raster.texels().end(),
                             c.color.texels().begin(), c.color.texels().end()))
          << c.name << " colour";
    }
    if (const IntensityDescription* d = c.intensity.description()) {
      const IntensityLayer raster = rasterise(*d, doc.highlight.layerSize);
      EXPECT_TRUE(std::equal(raster.texels().begin(), raster.texels().end(),
                             c.intensity.texels().begin(), c.intensity.texels().end()))
          << c.name << " intensity";
    }
  }
}

GradientOp layerGradient(int config, LayerKind layer, GradientKind kind, double opacity = 1) {
  GradientOp g;
  g.config = config;
  g.layer = layer;
  g.kind = kind;
  g.start = {0.3, 0.4};
  g.end = {0.8, 0.6};
  g.stops = {{0, {0.9, 0.2, 0.1}}, {0.5, {0.1, 0.8, 0.3}}, {1, {0.2, 0.1, 0.9}}};
  g.opacity = opacity;
  return g;
}

TEST(LayerDescription, ThePaperExamplesGradientsAreDescribedAndExact) {
  // fig8 and fig10: a fill plus one layer-space gradient per layer; fig10's bitangent colour
  // has a brush stroke over its gradient, so it is texels only.
  const Document fig8 = example("fig8-dispersion");
  for (const Configuration& c : fig8.highlight.configs) {
    ASSERT_NE(c.color.description(), nullptr) << c.name;
    ASSERT_NE(c.intensity.description(), nullptr) << c.name;
    EXPECT_EQ(c.color.description()->gradients.size(), 1u);
    EXPECT_EQ(c.color.description()->fill, glm::vec3(1));
  }
  EXPECT_EQ(fig8.highlight.configs[1].color.description()->gradients[0].stops.size(), 6u);
  expectDescriptionsExact(fig8);
  const Document fig10 = example("fig10-colours");
  EXPECT_NE(fig10.highlight.configs[0].color.description(), nullptr);
  EXPECT_NE(fig10.highlight.configs[1].color.description(), nullptr);
  EXPECT_EQ(fig10.highlight.configs[2].color.description(), nullptr);  // the brush dropped it
  for (const Configuration& c : fig10.highlight.configs)
    EXPECT_NE(c.intensity.description(), nullptr);
  expectDescriptionsExact(fig10);
  // fig9's brush strokes: texels only.
  EXPECT_EQ(example("fig9-smiley").highlight.configs[0].intensity.description(), nullptr);
  expectDescriptionsExact(example("fig7-trefoil"));
  expectDescriptionsExact(example("default"));
}

TEST(LayerDescription, RandomDescriptionsRasteriseToTheGradientOpsTexels) {
  // Ops applied one by one against rasterising the description they leave, for random
  // gradients of every kind on both layers, fills and opacities.
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Document doc = example("default");
    doc.highlight.layerSize = 32;
    doc.highlight.configs[0] =
        makeConfiguration("c", {0, 0, 1}, static_cast<int>(doc.highlight.angles.size()), 0.3, 32,
                          Rgb(u(rng), u(rng), u(rng)), u(rng));
    const int gradients = 1 + trial % 4;
    for (int i = 0; i < gradients; ++i) {
      for (LayerKind layer : {LayerKind::Color, LayerKind::Intensity}) {
        GradientOp g = layerGradient(0, layer, static_cast<GradientKind>((trial + i) % 3), u(rng));
        g.start = {u(rng), u(rng)};
        g.end = {u(rng) * 1.5 - 0.25, u(rng) * 1.5 - 0.25};
        ASSERT_TRUE(applyOp(doc, g).ok());
      }
    }
    const Configuration& c = doc.highlight.configs[0];
    ASSERT_NE(c.color.description(), nullptr);
    ASSERT_NE(c.intensity.description(), nullptr);
    EXPECT_EQ(c.color.description()->gradients.size(), static_cast<std::size_t>(gradients));
    expectDescriptionsExact(doc);
  }
}

TEST(LayerDescription, EveryOtherWriteDropsItAndChangesNoTexel) {
  const Document fig8 = example("fig8-dispersion");
  BrushStrokeOp brush;
  brush.config = 1;
  brush.layer = LayerKind::Color;
  brush.points = {{0.4, 0.5}, {0.6, 0.5}};
  GradientOp plane = layerGradient(1, LayerKind::Color, GradientKind::Linear);
  plane.space = PaintSpace::Plane;
  SetLayerOp set{1, LayerKind::Color, 2, 1, {1, 0, 0, 0, 1, 0}};
  RestoreTilesOp restore{1, LayerKind::Color, {}};
  restore.tiles.push_back({0, 0, std::vector<float>(kTileSize * kTileSize * 3, 0.5f)});
  FilterOp gain{1, FilterKind::Gain, 0.5};
  FilterOp blur{1, FilterKind::Blur, 1.5};
  const std::vector<std::pair<Op, LayerKind>> cases = {
      {brush, LayerKind::Color},   {plane, LayerKind::Color},    {set, LayerKind::Color},
      {restore, LayerKind::Color}, {gain, LayerKind::Intensity}, {blur, LayerKind::Intensity},
  };
  for (const auto& [op, layer] : cases) {
    SCOPED_TRACE(opKindName(op));
    Document doc = fig8;
    ASSERT_TRUE(applyOp(doc, op).ok());
    const Configuration& c = doc.highlight.configs[1];
    if (layer == LayerKind::Color)
      EXPECT_EQ(c.color.description(), nullptr);
    else
      EXPECT_EQ(c.intensity.description(), nullptr);
    // The layer it did not write keeps its description.
    EXPECT_NE(layer == LayerKind::Color ? static_cast<const void*>(c.intensity.description())
                                        : static_cast<const void*>(c.color.description()),
              nullptr);
    // The same texels as the op gives on a layer that never had a description.
    Document plain = fig8;
    plain.highlight.configs[1].color.texels();  // a non-const access drops the description
    plain.highlight.configs[1].intensity.texels();
    ASSERT_EQ(plain.highlight.configs[1].color.description(), nullptr);
    ASSERT_TRUE(applyOp(plain, op).ok());
    const auto same = [](const auto& a, const auto& b) {
      return std::equal(a.texels().begin(), a.texels().end(), b.texels().begin(), b.texels().end());
    };
    EXPECT_TRUE(same(plain.highlight.configs[1].color, c.color));
    EXPECT_TRUE(same(plain.highlight.configs[1].intensity, c.intensity));
  }
  // A write that changes nothing keeps it: a stroke that covers no texel, a blur of 0.
  BrushStrokeOp outside = brush;
  outside.points = {{5, 5}};
  for (const Op& op : {Op(outside), Op(FilterOp{1, FilterKind::Blur, 0})}) {
    Document doc = fig8;
    ASSERT_TRUE(applyOp(doc, op).ok());
    EXPECT_TRUE(doc.highlight.configs[1] == fig8.highlight.configs[1]);
  }
}

TEST(LayerDescription, AFillStartsOneAndGradientsAppend) {
  Document doc = example("fig9-smiley");  // intensity painted: texels only
  ASSERT_EQ(doc.highlight.configs[0].intensity.description(), nullptr);
  // A layer-space gradient over texels stays texels.
  ASSERT_TRUE(applyOp(doc, layerGradient(0, LayerKind::Intensity, GradientKind::Radial)).ok());
  EXPECT_EQ(doc.highlight.configs[0].intensity.description(), nullptr);
  // A fill (set-layer of one pixel) makes it uniform; the next gradient starts a description.
  ASSERT_TRUE(applyOp(doc, SetLayerOp{0, LayerKind::Intensity, 1, 1, {0.25f}}).ok());
  ASSERT_TRUE(applyOp(doc, layerGradient(0, LayerKind::Intensity, GradientKind::Angular)).ok());
  const IntensityDescription* d = doc.highlight.configs[0].intensity.description();
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->fill, 0.25f);
  ASSERT_EQ(d->gradients.size(), 1u);
  EXPECT_EQ(d->gradients[0].kind, GradientKind::Angular);
  expectDescriptionsExact(doc);
}

TEST(LayerDescription, PastTheLimitsTheLayerIsTexelsWithTheSameTexels) {
  Document doc = example("fig8-dispersion");  // one gradient on config 0's colour
  const ColorDescription first = *doc.highlight.configs[0].color.description();
  ColorDescription all = first;
  for (std::size_t i = 1; i < kMaxDescribedGradients; ++i) {
    const GradientOp g = layerGradient(0, LayerKind::Color, GradientKind::Linear, 0.5);
    ASSERT_TRUE(applyOp(doc, g).ok());
    all.gradients.push_back({g.kind, g.start, g.end, g.stops, g.opacity});
  }
  ASSERT_NE(doc.highlight.configs[0].color.description(), nullptr);
  EXPECT_EQ(*doc.highlight.configs[0].color.description(), all);
  // The fifth gradient.
  const GradientOp fifth = layerGradient(0, LayerKind::Color, GradientKind::Radial, 0.7);
  ASSERT_TRUE(applyOp(doc, fifth).ok());
  EXPECT_EQ(doc.highlight.configs[0].color.description(), nullptr);
  all.gradients.push_back({fifth.kind, fifth.start, fifth.end, fifth.stops, fifth.opacity});
  EXPECT_FALSE(withinDescriptionLimits(all));
  const ColorLayer raster = rasterise(all, doc.highlight.layerSize);  // rasterise knows no limit
  EXPECT_TRUE(std::equal(raster.texels().begin(), raster.texels().end(),
                         doc.highlight.configs[0].color.texels().begin(),
                         doc.highlight.configs[0].color.texels().end()));
  // Too many stops in one gradient.
  Document stops = example("fig8-dispersion");
  GradientOp many = layerGradient(1, LayerKind::Intensity, GradientKind::Linear, 0.5);
  many.stops.clear();
  for (std::size_t i = 0; i <= kMaxDescribedStops; ++i)
    many.stops.push_back({static_cast<double>(i) / static_cast<double>(kMaxDescribedStops),
                          Rgb(static_cast<double>(i % 2))});
  IntensityDescription expected = *stops.highlight.configs[1].intensity.description();
  ASSERT_TRUE(applyOp(stops, many).ok());
  EXPECT_EQ(stops.highlight.configs[1].intensity.description(), nullptr);
  expected.gradients.push_back({many.kind, many.start, many.end, many.stops, many.opacity});
  const IntensityLayer r = rasterise(expected, stops.highlight.layerSize);
  EXPECT_TRUE(std::equal(r.texels().begin(), r.texels().end(),
                         stops.highlight.configs[1].intensity.texels().begin(),
                         stops.highlight.configs[1].intensity.texels().end()));
}

TEST(LayerDescription, UndoAndEffectsBringItBack) {
  const Document fig8 = example("fig8-dispersion");
  BrushStrokeOp brush;
  brush.config = 2;
  brush.layer = LayerKind::Intensity;
  brush.points = {{0.5, 0.5}};
  const std::vector<Op> ops = {layerGradient(2, LayerKind::Intensity, GradientKind::Radial, 0.5),
                               brush, FilterOp{2, FilterKind::Gamma, 2},
                               SetLayerOp{2, LayerKind::Intensity, 1, 1, {0.5f}}};
  for (const Op& op : ops) {
    SCOPED_TRACE(opKindName(op));
    Document doc = fig8;
    Result<AppliedOp> applied = applyOp(doc, op);
    ASSERT_TRUE(applied.ok());
    // The effect applied to the document before gives the one after, description included.
    Document mirror = fig8;
    ASSERT_TRUE(applyOp(mirror, effectOf(doc, op, applied->inverse)).ok());
    EXPECT_TRUE(mirror == doc);
    EXPECT_EQ(mirror.highlight.configs[2].intensity.description() != nullptr,
              std::holds_alternative<GradientOp>(op));
    // Undo: the texels and the description of before.
    ASSERT_TRUE(applyOp(doc, applied->inverse).ok());
    doc.version = fig8.version;
    EXPECT_TRUE(doc == fig8);
    ASSERT_NE(doc.highlight.configs[2].intensity.description(), nullptr);
    expectDescriptionsExact(doc);
  }
}

TEST(LayerDescription, ARestoreTilesDescriptionIsKeptOnlyWhenExact) {
  Document doc = example("fig8-dispersion");
  const ColorDescription d = *doc.highlight.configs[0].color.description();
  // Named for the layer it does not restore: refused, with the field.
  RestoreTilesOp wrong{0, LayerKind::Intensity, {}};
  wrong.colorDescription = d;
  const std::vector<Problem> problems = validateOp(doc, wrong);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].pointer, "/colorDescription");
  // A bad gradient inside it: the field's pointer.
  RestoreTilesOp bad{0, LayerKind::Color, {}};
  bad.colorDescription = d;
  bad.colorDescription->gradients[0].end = bad.colorDescription->gradients[0].start;
  ASSERT_FALSE(validateOp(doc, bad).empty());
  EXPECT_EQ(validateOp(doc, bad)[0].pointer, "/colorDescription/gradients/0/end");
  // A description that is not the texels' rasterisation is not kept; the texels stay.
  RestoreTilesOp other{0, LayerKind::Color, {}};
  other.colorDescription = d;
  other.colorDescription->gradients[0].stops[1].color = Rgb(0.5);
  const ColorLayer before = doc.highlight.configs[0].color;
  ASSERT_TRUE(applyOp(doc, other).ok());
  EXPECT_EQ(doc.highlight.configs[0].color.description(), nullptr);
  EXPECT_TRUE(std::equal(before.texels().begin(), before.texels().end(),
                         doc.highlight.configs[0].color.texels().begin(),
                         doc.highlight.configs[0].color.texels().end()));
  // The right one is.
  RestoreTilesOp right{0, LayerKind::Color, {}};
  right.colorDescription = d;
  ASSERT_TRUE(applyOp(doc, right).ok());
  ASSERT_NE(doc.highlight.configs[0].color.description(), nullptr);
  EXPECT_EQ(*doc.highlight.configs[0].color.description(), d);
}

TEST(LayerDescription, CopiesShareItAndEqualityComparesIt) {
  const Document fig8 = example("fig8-dispersion");
  const Document copy = fig8;  // O(configurations): the description is shared, not copied
  EXPECT_TRUE(
      copy.highlight.configs[0].color.sharesDescriptionWith(fig8.highlight.configs[0].color));
  EXPECT_EQ(copy.highlight.configs[0].color.description(),
            fig8.highlight.configs[0].color.description());
  // Same texels, no description: not equal.
  ColorLayer stripped = fig8.highlight.configs[0].color;
  stripped.setDescriptionUnchecked(nullptr);
  EXPECT_FALSE(stripped == fig8.highlight.configs[0].color);
  EXPECT_TRUE(stripped.sharesStorageWith(fig8.highlight.configs[0].color));
}

// The twin really is analytic: at a radial gradient's tip the texels' bilinear lookup rounds the
// cone off, the description does not (fig8's normal configuration, white at the centre). Both
// the GPU and the twin show the description's value; the texture path shows the texels'.
TEST(LayerDescription, TheTwinEvaluatesADescribedLayerNotItsTexels) {
  const Document fig8 = example("fig8-dispersion");
  const HighlightEvaluator described(fig8.highlight, {}, chooseLayerStorage(fig8.highlight));
  StorageOptions texels;
  texels.describe = false;
  const HighlightEvaluator textured(fig8.highlight, {}, chooseLayerStorage(fig8.highlight, texels));
  const HighlightSample a = described.sampleOnPlane({0, 0, 1}, {0, 0});
  const HighlightSample b = textured.sampleOnPlane({0, 0, 1}, {0, 0});
  EXPECT_DOUBLE_EQ(a.intensity, 1.0);  // the stop's value at t = 0, exactly
  EXPECT_LT(b.intensity, 1.0 - 1e-3);  // four texels around the tip, each below it
}

// The paper's budget (section 4: "less than 40 KB"): gpuMemory() of fig8 needs no texture now;
// fig10's one painted colour layer is its only slice.
TEST(LayerDescription, GpuMemoryCountsParametersAndOnlyTheSlicesNeeded) {
  const Document fig8 = example("fig8-dispersion");
  const GpuMemoryReport m8 = gpuMemory(fig8.highlight);
  EXPECT_EQ(m8.layerBytes, 0u);
  EXPECT_EQ(m8.storage.channels, LayerChannels::None);
  // Per layer: 32 bytes a gradient, 16 a stop: (2 + 2 stops) + (2 + 2) for the normal
  // configuration, (2 + 6) + (2 + 3) for each grazing one, times 16 bytes.
  EXPECT_EQ(m8.parameterBytes, (4 + 4 + 2 * (8 + 5)) * 16u);
  EXPECT_LE(m8.totalBytes(), 40960u);
  const Document fig10 = example("fig10-colours");
  const GpuMemoryReport m10 = gpuMemory(fig10.highlight);
  EXPECT_EQ(m10.storage.sliceCount(), 1);
  EXPECT_EQ(m10.storage.sliced, 4u);  // the bitangent configuration's painted colour
  EXPECT_EQ(m10.layerBytes, m10.storage.sliceBytes());
  EXPECT_EQ(m10.storage.source(2, LayerKind::Color), LayerSource::Texture);
  EXPECT_EQ(m10.storage.source(2, LayerKind::Intensity), LayerSource::Description);
  EXPECT_EQ(m10.storage.source(0, LayerKind::Color), LayerSource::Description);
  // The texture path (describe off) is the layout before: a slice per configuration.
  StorageOptions texels;
  texels.describe = false;
  const GpuMemoryReport t10 =
      gpuMemory(fig10.highlight, chooseLayerStorage(fig10.highlight, texels));
  EXPECT_EQ(t10.storage.sliceCount(), 3);
  EXPECT_EQ(t10.parameterBytes, 0u);
  EXPECT_GT(t10.totalBytes(), m10.totalBytes());
  std::printf("fig8 %zu bytes, fig10 %zu bytes (texture %zu, %s %d x %d)\n", m8.totalBytes(),
              m10.totalBytes(), m10.layerBytes,
              m10.storage.precision == TexelPrecision::Half ? "half" : "8-bit", m10.storage.width,
              m10.storage.height);
}

}  // namespace
}  // namespace glint
