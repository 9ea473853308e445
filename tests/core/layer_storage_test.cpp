#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/layer_storage.h"
#include "glint/core/memory.h"

namespace glint {
namespace {

Document built(const std::string& id) {
  auto recipe = exampleRecipe(id);
  EXPECT_TRUE(recipe.has_value()) << id;
  auto doc = buildRecipe(*recipe);
  EXPECT_TRUE(doc.ok()) << id;
  return doc.value();
}

// Every example's choice, its bound and its bytes (printed: the numbers of docs/model.md).
TEST(LayerStorage, EveryExampleIsStoredWithinTheBound) {
  for (const std::string& id : exampleIds()) {
    const Document doc = built(id);
    const auto start = std::chrono::steady_clock::now();
    const LayerStorage s = chooseLayerStorage(doc.highlight);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const GpuMemoryReport m = gpuMemory(doc.highlight);
    std::printf("%s: %s %s %dx%d, E %.3g steps, %zu + %zu = %zu bytes, chosen in %.1f ms\n",
                id.c_str(), toString(s.channels),
                s.precision == TexelPrecision::Half ? "half" : "8-bit", s.width, s.height,
                storageError(doc.highlight, s) * 255, m.curveBytes, m.layerBytes, m.totalBytes(),
                ms);
    EXPECT_EQ(m.storage, s) << id;
    EXPECT_LE(storageError(doc.highlight, s), kDefaultStorageTolerance) << id;
  }
}

// A highlight of one configuration whose layers are `color` and `intensity` (side n).
Highlight oneConfiguration(int n, const std::function<glm::vec3(double, double)>& color,
                           const std::function<float(double, double)>& intensity,
                           Parameterisation p = Parameterisation::Cartesian) {
  Highlight h = built("default").highlight;
  h.layerSize = n;
  Configuration& c = h.configs[0];
  c.parameterisation = p;
  c.color = ColorLayer(n, n, glm::vec3(1));
  c.intensity = IntensityLayer(n, n, 1.f);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double a = (x + 0.5) / n, b = (y + 0.5) / n;
      c.color.at(x, y) = color(a, b);
      c.intensity.at(x, y) = intensity(a, b);
    }
  return h;
}

glm::vec3 white(double, double) {
  return glm::vec3(1);
}

// The texture path for every layer (described layers as texels too).
StorageOptions texelsOnly() {
  StorageOptions o;
  o.describe = false;
  return o;
}

TEST(LayerStorage, LayersThatVaryAlongOneAxisTakeOneColumn) {
  // fig7: linear gradients in b on every layer, as texels (described, they take no texture).
  const Highlight h = built("fig7-trefoil").highlight;
  EXPECT_EQ(chooseLayerStorage(h).channels, LayerChannels::None);
  const LayerStorage s = chooseLayerStorage(h, texelsOnly());
  EXPECT_EQ(s.channels, LayerChannels::ColorIntensity);
  EXPECT_EQ(s.width, 1);
  EXPECT_EQ(s.height, 128);
  EXPECT_LE(storageError(h, s), kDefaultStorageTolerance);
  // One more halving of either axis breaks the bound: the choice is the smallest on its ladder.
  LayerStorage shorter = s;
  shorter.height = 64;
  EXPECT_GT(storageError(h, shorter), kDefaultStorageTolerance);
}

TEST(LayerStorage, UniformLayersTakeNoTexture) {
  const Highlight h = oneConfiguration(16, white, [](double, double) { return 0.7f; });
  EXPECT_EQ(chooseLayerStorage(h).channels, LayerChannels::None);
  EXPECT_EQ(gpuMemory(h).layerBytes, 0u);
}

TEST(LayerStorage, SharpEdgesKeepTheFullSize) {
  // A checkerboard of 2x2-texel squares: any halving moves an edge by a whole code range.
  const Highlight h = oneConfiguration(
      32, white, [](double a, double b) { return (int(a * 16) + int(b * 16)) % 2 ? 1.f : 0.f; });
  const LayerStorage s = chooseLayerStorage(h);
  EXPECT_EQ(s.channels, LayerChannels::Intensity);
  EXPECT_EQ(s.width, 32);
  EXPECT_EQ(s.height, 32);
}

TEST(LayerStorage, ValuesAboveOneStayHalf) {
  // HDR intensity (up to 5): 8 bits would clip it, so the bound rules Unorm8 out.
  const Highlight h =
      oneConfiguration(32, white, [](double a, double b) { return float(1 + 4 * a * b); });
  const LayerStorage s = chooseLayerStorage(h);
  EXPECT_EQ(s.precision, TexelPrecision::Half);
  LayerStorage eight = s;
  eight.precision = TexelPrecision::Unorm8;
  EXPECT_GT(storageError(h, eight), 1.0);
}

TEST(LayerStorage, EightBitColourWhereItsRoundingIsInvisible) {
  // A colour-only layer with a smooth ripple in both axes, values in [0.2, 0.9]: sRGB 8-bit
  // rounds by at most half a step, within the bound; Half would need twice the bytes.
  const Highlight h = oneConfiguration(
      32,
      [](double a, double b) {
        const float v = float(0.55 + 0.35 * std::sin(6 * a) * std::cos(5 * b));
        return glm::vec3(v, 0.5f, 1.f - v);
      },
      [](double, double) { return 1.f; });
  const LayerStorage s = chooseLayerStorage(h);
  EXPECT_EQ(s.channels, LayerChannels::Color);
  EXPECT_EQ(s.precision, TexelPrecision::Unorm8);
  EXPECT_LE(storageError(h, s), kDefaultStorageTolerance);
  StorageOptions noEight;
  noEight.eightBit = false;
  EXPECT_EQ(chooseLayerStorage(h, noEight).precision, TexelPrecision::Half);
  EXPECT_LE(gpuMemory(h).layerBytes, gpuMemory(h, chooseLayerStorage(h, noEight)).layerBytes);
}

// E is a maximum over all of the layer space a lookup can read, not over samples: no point
// exceeds it.
TEST(LayerStorage, TheErrorBoundHoldsEverywhereInLayerSpace) {
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> unit(0, 1);
  for (const char* id : {"fig7-trefoil", "fig8-dispersion", "default"}) {
    SCOPED_TRACE(id);
    const Highlight h = built(id).highlight;
    LayerStorage s = chooseLayerStorage(h, texelsOnly());  // their layers as texels
    s.width = std::max(1, s.width / 2);                    // a reduced layout with a visible error
    s.height = 48;
    const double bound = storageError(h, s);
    EXPECT_GT(bound, 0);
    const std::vector<std::uint8_t> bytes = encodeLayers(h, s);
    double seen = 0;
    for (std::size_t k = 0; k < h.configs.size(); ++k) {
      const Configuration& c = h.configs[k];
      const DecodedSlice d = decodeSlice(bytes.data() + k * s.sliceBytes(), s);
      const HorizontalWrap wrap = layerWrap(c.parameterisation);
      for (int i = 0; i < 20000; ++i) {
        const double a = unit(rng), b = unit(rng);
        // A Cartesian layer is read inside the disc of radius 1/2 only (layer_storage.h).
        const bool read = c.parameterisation == Parameterisation::Polar ||
                          (a - 0.5) * (a - 0.5) + (b - 0.5) * (b - 0.5) < 0.25;
        if (!read) continue;
        if (!d.intensity.empty()) {  // the stored channels only
          const double f = sampleBilinear(c.intensity, a, b, wrap);
          const double g = sampleBilinear(d.intensity, a, b, wrap);
          seen = std::max(seen, std::abs(perceptualValue(g) - perceptualValue(f)));
        }
        if (!d.color.empty()) {
          const Rgb f = sampleBilinear(c.color, a, b, wrap),
                    g = sampleBilinear(d.color, a, b, wrap);
          for (int ch = 0; ch < 3; ++ch)
            seen = std::max(seen, std::abs(perceptualValue(g[ch]) - perceptualValue(f[ch])));
        }
      }
    }
    EXPECT_LE(seen, bound * (1 + 1e-9));
    EXPECT_GT(seen, bound * 0.5);  // and it is not a loose bound
  }
}

TEST(LayerStorage, EncodingRoundTripsWithinHalfAStep) {
  const Highlight h = oneConfiguration(
      8, [](double a, double b) { return glm::vec3(float(a), float(b * b), 0.003f); },
      [](double a, double) { return float(a); });
  LayerStorage s = fullLayerStorage(h);
  s.precision = TexelPrecision::Unorm8;
  const DecodedSlice d = decodeSlice(encodeLayers(h, s).data(), s);
  for (std::size_t i = 0; i < d.color.size(); ++i) {
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_LE(std::abs(perceptualValue(d.color.texels()[i][ch]) -
                         perceptualValue(h.configs[0].color.texels()[i][ch])),
                0.5 / 255 + 1e-6);
    // Intensity is linear 8-bit: half a step of 1/255 in linear units.
    EXPECT_LE(std::abs(d.intensity.texels()[i] - h.configs[0].intensity.texels()[i]),
              0.5 / 255 + 1e-6);
  }
}

// The CPU twin reads what the GPU holds: the decoded slices, at their size, with the same
// addressing; the document's evaluator reads the full layers.
TEST(LayerStorage, TheTwinSamplesTheStoredTexels) {
  const Highlight h = built("default").highlight;
  LayerStorage s = chooseLayerStorage(h, texelsOnly());
  s.height = 16;  // coarse, so that the two evaluators differ visibly
  const HighlightEvaluator document(h), twin(h, {}, s);
  const DecodedSlice d = decodeSlice(encodeLayers(h, s).data(), s);
  double largest = 0;
  for (double r : {0.05, 0.11, 0.17, 0.23}) {
    const Vec2 p(r * std::cos(0.4), r * std::sin(0.4));
    const HighlightSample a = document.sampleOnPlane({0, 0, 1}, p);
    const HighlightSample b = twin.sampleOnPlane({0, 0, 1}, p);
    ASSERT_TRUE(b.inside);
    const Vec2 ab = layerFromTexture(h.configs[0].parameterisation, b.uv[0]);
    EXPECT_NEAR(b.intensity,
                sampleBilinear(d.intensity, ab.x, ab.y, layerWrap(h.configs[0].parameterisation)),
                1e-12);
    largest = std::max(largest, std::abs(a.intensity - b.intensity));
  }
  EXPECT_GT(largest, 1e-3);
}

// Issue 18's target, each paper example <= 40 KB on the GPU. With described layers evaluated
// from their parameters, default, fig7 and fig8 need no texture at all and fig9 keeps its brush
// dabs as texels; fig10's one painted colour layer (a radial gradient with a brush stroke over
// it) is its only texture slice, and the pinned miss is that slice: its dabs and the gradient's
// tip keep it at the full size (halving either axis moves them by more than 10 steps).
TEST(LayerStorage, PaperExamplesAgainstTheFortyKilobyteBudget) {
  for (const std::string& id : exampleIds()) {
    SCOPED_TRACE(id);
    const Highlight h = built(id).highlight;
    const GpuMemoryReport m = gpuMemory(h);
    std::printf("%s: %zu bytes (curves %zu, texture %zu, parameters %zu)\n", id.c_str(),
                m.totalBytes(), m.curveBytes, m.layerBytes, m.parameterBytes);
    if (id == "fig10-colours") {
      EXPECT_GT(m.totalBytes(), 40u * 1024);
      EXPECT_EQ(m.storage.sliceCount(), 1);
      EXPECT_EQ(m.storage.width, h.layerSize);
      EXPECT_EQ(m.storage.height, h.layerSize);
      for (bool widthHalved : {true, false}) {
        LayerStorage half = m.storage;
        (widthHalved ? half.width : half.height) /= 2;
        EXPECT_GT(storageError(h, half), 10 * kDefaultStorageTolerance);
      }
    } else {
      EXPECT_LE(m.totalBytes(), 40u * 1024);
    }
    // The texture path alone missed it for fig8 and fig10 (the layout before descriptions).
    const GpuMemoryReport texels = gpuMemory(h, chooseLayerStorage(h, texelsOnly()));
    EXPECT_LE(m.totalBytes(), texels.totalBytes());
    if (id == "fig8-dispersion" || id == "fig10-colours") {
      EXPECT_EQ(texels.storage, fullLayerStorage(h));
    }
  }
}

}  // namespace
}  // namespace glint
