#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/memory.h"
#include "test_util.h"

namespace glint {
namespace {

Document exampleDocument(const std::string& id) {
  auto recipe = exampleRecipe(id);
  EXPECT_TRUE(recipe.has_value());
  auto doc = buildRecipe(*recipe);
  EXPECT_TRUE(doc.ok()) << doc.error();
  return doc.value();
}

// A view direction that lands at plane point (x, y) for a given frame and light.
Vec3 viewAt(const ShadingInputs& in, double x, double y) {
  const LocalFrame f = makeLocalFrame(in.normal, in.tangent);
  const Vec3 l = glm::normalize(in.light);
  const SketchPlaneFrame p = makeSketchPlaneFrame(f, mirrorDirection(f.normal, l));
  return x * p.x + y * p.y + std::sqrt(std::max(0.0, 1 - x * x - y * y)) * p.r;
}

ShadingInputs upright(Vec3 light) {
  return {{0, 0, 1}, {1, 0, 0}, glm::normalize(light), {0, 0, 1}};
}

TEST(Evaluator, CentreOfTheDefaultHighlightIsBrightAndFallsOff) {
  const Document doc = makeDefaultDocument();
  HighlightEvaluator ev(doc.highlight);
  ShadingInputs in = upright({0.2, 0.1, 1});
  in.view = mirrorDirection(in.normal, in.light);
  const Rgb centre = ev.highlight(in);
  EXPECT_GT(centre.x, 0.9);
  double last = centre.x;
  for (double r = 0.05; r < 0.5; r += 0.05) {
    in.view = viewAt(in, r, 0);
    const double v = ev.highlight(in).x;
    EXPECT_LE(v, last + 1e-12);
    last = v;
  }
  EXPECT_EQ(last, 0.0);  // outside the curve (radius 0.35)
}

TEST(Evaluator, HighlightAndSampleAgree) {
  const Document doc = exampleDocument("fig7-trefoil");
  HighlightEvaluator ev(doc.highlight);
  std::mt19937 rng(21);
  for (int i = 0; i < 2000; ++i) {
    ShadingInputs in{test::randomDirection(rng), test::randomDirection(rng),
                     test::randomDirection(rng), test::randomDirection(rng)};
    EXPECT_LT(test::maxAbs(ev.highlight(in) - ev.sample(in).highlight), 1e-15);
  }
}

TEST(Evaluator, MirrorSymmetricCurveGivesMirrorSymmetricHighlight) {
  // A curve symmetric about the plane's x axis (theta -> -theta) with symmetric layers gives the
  // same highlight at (x, y) and (x, -y).
  Document doc = makeDefaultDocument();
  auto& pts = doc.highlight.configs[0].points;
  const int n = static_cast<int>(pts.size());
  for (int i = 0; i < n; ++i) {
    const double theta = kTwoPi * i / n;
    const double r = 0.25 + 0.08 * std::cos(theta) + 0.05 * std::cos(2 * theta);
    const double dr = -0.08 * std::sin(theta) - 0.1 * std::sin(2 * theta);
    pts[i] = {r, dr, dr};
  }
  HighlightEvaluator ev(doc.highlight);
  ShadingInputs in = upright({0.3, 0.2, 1});
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> u(-0.45, 0.45);
  for (int i = 0; i < 500; ++i) {
    const double x = u(rng), y = u(rng);
    in.view = viewAt(in, x, y);
    const Rgb a = ev.highlight(in);
    in.view = viewAt(in, x, -y);
    const Rgb b = ev.highlight(in);
    // Polar layers sample angle theta and 2pi - theta: texel centres mirror about the seam, so the
    // bilinear values agree to float precision of the layer.
    EXPECT_LT(test::maxAbs(a - b), 1e-6) << x << " " << y;
  }
}

TEST(Evaluator, AtAKeyDirectionTheBlendReproducesThatKey) {
  const Document doc = exampleDocument("fig7-trefoil");
  HighlightEvaluator ev(doc.highlight);
  for (int k = 0; k < 3; ++k) {
    Highlight only = doc.highlight;
    only.configs = {doc.highlight.configs[k]};
    HighlightEvaluator single(only);
    // The light exactly at key k; the tangent and bitangent keys are on the horizon, where the
    // fade is 0, so evaluate on the plane at the key's weights.
    const Vec3 key = doc.highlight.configs[k].key;
    for (double x = -0.4; x <= 0.4; x += 0.1)
      for (double y = -0.4; y <= 0.4; y += 0.1) {
        const HighlightSample blended = ev.sampleOnPlane(key, {x, y});
        const HighlightSample alone = single.sampleOnPlane(key, {x, y});
        EXPECT_EQ(blended.weights[k], 1.0);
        EXPECT_LT(test::maxAbs(blended.highlight - alone.highlight), 1e-12);
      }
  }
}

TEST(Evaluator, Figure7IsYellowHalfwayBetweenNormalAndBitangent) {
  const Document doc = exampleDocument("fig7-trefoil");
  HighlightEvaluator ev(doc.highlight);
  ShadingInputs in = upright({0, 1, 1});  // halfway between N and B
  in.view = mirrorDirection(in.normal, in.light);
  const HighlightSample s = ev.sample(in);
  EXPECT_NEAR(s.weights[0], 0.5, 1e-12);
  EXPECT_NEAR(s.weights[2], 0.5, 1e-12);
  EXPECT_GT(s.highlight.r, 0.3);
  EXPECT_GT(s.highlight.g, 0.3);
  EXPECT_GT(s.highlight.r, 3 * s.highlight.b);
  EXPECT_GT(s.highlight.g, 3 * s.highlight.b);
  // Toward the bitangent it turns red.
  in.light = glm::normalize(Vec3(0, 3, 1));
  in.view = mirrorDirection(in.normal, in.light);
  const Rgb redder = ev.highlight(in);
  EXPECT_GT(redder.r, 2 * redder.g);
}

TEST(Evaluator, HardCasesAreFinite) {
  const Document doc = exampleDocument("fig7-trefoil");
  HighlightEvaluator ev(doc.highlight);
  const Vec3 n(0, 0, 1), t(1, 0, 0);
  const std::vector<ShadingInputs> cases = {
      {n, t, {1, 0, 0}, {0, 0, 1}},            // light on the horizon, R along -T... the seam
      {n, t, {-1, 0, 0}, {1, 0, 0}},           // light on the horizon, R along T
      {n, t, {0.3, 0.2, -0.5}, {0, 0, 1}},     // light below the horizon
      {n, t, {0.2, 0.1, 1}, {-0.2, -0.1, 1}},  // view exactly on R
      {n, t, {0.2, 0.1, 1}, {1, 0, 1e-9}},     // view grazing
      {n, {0, 1e-12, 1}, {0.2, 0.1, 1}, {0.1, 0, 1}},  // N and T nearly parallel
      {n * 1e6, t * 1e-6, {2, 1, 10}, {-3, -1, 9}},    // unnormalised inputs
      {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}},    // nothing at all
      {{NAN, 0, 1}, t, {0, 0, 1}, {INFINITY, 0, 1}},   // non-finite
      {{0.00038527316, 0.00038460016, -0.99999988079}, t, {0, 0, -1}, {0.1, 0, -1}},
  };
  for (const ShadingInputs& in : cases) {
    const HighlightSample s = ev.sample(in);
    EXPECT_TRUE(test::finite(s.highlight));
    EXPECT_TRUE(test::finite(shade(doc.scene, ev, in)));
    for (int k = 0; k < s.weights.count; ++k) EXPECT_TRUE(std::isfinite(s.weights[k]));
  }
  // On and below the horizon nothing is lit.
  EXPECT_EQ(ev.highlight(cases[0]), Rgb(0));
  EXPECT_EQ(ev.highlight(cases[2]), Rgb(0));
}

TEST(Evaluator, RandomInputsGiveFiniteBoundedResults) {
  for (const std::string& id : exampleIds()) {
    const Document doc = exampleDocument(id);
    HighlightEvaluator ev(doc.highlight);
    std::mt19937 rng(23);
    for (int i = 0; i < 5000; ++i) {
      ShadingInputs in{test::randomDirection(rng), test::randomDirection(rng),
                       test::randomDirection(rng), test::randomDirection(rng)};
      const HighlightSample s = ev.sample(in);
      ASSERT_TRUE(test::finite(s.highlight)) << id;
      EXPECT_GE(std::min({s.highlight.r, s.highlight.g, s.highlight.b}), 0.0);
      EXPECT_LE(test::maxAbs(s.highlight), 1.0 + 1e-6) << id;
    }
  }
}

TEST(Evaluator, SmallChangesOfLightOrViewGiveSmallChanges) {
  // Away from the outline (where the highlight is cut) and the view-on-R centre, the highlight
  // is continuous: a 1e-6 rotation of L or V moves it by well under 1e-3.
  const Document doc = exampleDocument("fig7-trefoil");
  HighlightEvaluator ev(doc.highlight);
  std::mt19937 rng(24);
  int checked = 0;
  for (int i = 0; i < 20000 && checked < 2000; ++i) {
    ShadingInputs in{test::randomDirection(rng), test::randomDirection(rng),
                     test::randomDirection(rng), test::randomDirection(rng)};
    const HighlightSample s = ev.sample(in);
    if (!s.inside || s.s > 0.95 || s.plane.radius < 1e-3) continue;
    ++checked;
    ShadingInputs moved = in;
    moved.light = glm::normalize(in.light + 1e-6 * test::randomDirection(rng));
    moved.view = glm::normalize(in.view + 1e-6 * test::randomDirection(rng));
    EXPECT_LT(test::maxAbs(ev.highlight(moved) - s.highlight), 1e-3);
  }
  EXPECT_GT(checked, 100);
}

TEST(Evaluator, FadesToZeroAtTheHorizon) {
  // As N.L -> 0 the highlight goes continuously to 0 (no jump at the terminator).
  const Document doc = makeDefaultDocument();
  HighlightEvaluator ev(doc.highlight);
  double previous = 1e9;
  for (double nDotL : {0.05, 0.02, 0.01, 0.005, 0.001, 0.0}) {
    const double s = std::sqrt(1 - nDotL * nDotL);
    ShadingInputs in = upright({s, 0, nDotL});
    in.view = mirrorDirection(in.normal, in.light);
    const double v = ev.highlight(in).r;
    EXPECT_LE(v, previous);
    previous = v;
  }
  EXPECT_EQ(previous, 0.0);
}

TEST(Evaluator, ShadeAddsDiffuseAndHighlightPerLight) {
  Document doc = makeDefaultDocument();
  doc.scene.diffuse = {0.5, 0.25, 0.1};
  doc.scene.lights = {{{0, 0, 1}, {1, 1, 1}}, {{1, 0, 0}, {2, 2, 2}}};
  HighlightEvaluator ev(doc.highlight);
  ShadingInputs in{{0, 0, 1}, {1, 0, 0}, {}, {0, 0, 1}};
  const Rgb c = shade(doc.scene, ev, in);
  ShadingInputs first = in;
  first.light = {0, 0, 1};
  const Rgb h = ev.highlight(first);
  // The second light is on the horizon: no diffuse, no highlight.
  EXPECT_NEAR(c.r, 0.5 + h.r, 1e-12);
  EXPECT_NEAR(c.g, 0.25 + h.g, 1e-12);
}

TEST(Evaluator, PickInfoNamesTheDominantConfigurationAndPlanePoint) {
  const Document doc = exampleDocument("fig7-trefoil");
  HighlightEvaluator ev(doc.highlight);
  ShadingInputs in = upright({0.1, 0.9, 0.4});
  in.view = viewAt(in, 0.05, 0.02);
  const HighlightSample s = ev.sample(in);
  EXPECT_EQ(s.dominant, 2);  // the bitangent key
  EXPECT_NEAR(s.plane.x, 0.05, 1e-12);
  EXPECT_NEAR(s.plane.y, 0.02, 1e-12);
  EXPECT_TRUE(s.inside);
  EXPECT_NEAR(s.uv[2].x, s.s, 1e-12);  // polar: u = s
}

TEST(Evaluator, TextureCoordinatesRoundTrip) {
  for (auto p : {Parameterisation::Polar, Parameterisation::Cartesian}) {
    const Vec2 uv = textureCoordinates(p, 0.6, 2.0);
    const Vec2 back = normalisedPolarFromTexture(p, uv);
    EXPECT_NEAR(back.x, 0.6, 1e-12);
    EXPECT_NEAR(back.y, 2.0, 1e-12);
  }
}

TEST(Memory, ReportsWhatTheGpuHolds) {
  const Document fig7 = exampleDocument("fig7-trefoil");
  const GpuMemoryReport r = gpuMemory(fig7.highlight, fullLayerStorage(fig7.highlight));
  EXPECT_EQ(r.curveBytes, 60u * (3 + 1) * 4 * 4);
  EXPECT_TRUE(r.colorTextured);
  // The full-size Half layout: one RGBA16F texel per layer texel and configuration.
  EXPECT_EQ(r.layerBytes, 3u * 128 * 128 * 8);
  // As texels (layer_storage.h, describe off): fig7's layers vary along b only, one column.
  StorageOptions texels;
  texels.describe = false;
  EXPECT_EQ(gpuMemory(fig7.highlight, chooseLayerStorage(fig7.highlight, texels)).layerBytes,
            3u * 1 * 128 * 8);
  // What the renderer stores: they are linear gradients over fills, evaluated from their
  // parameters (a gradient of 2 or 3 stops on each of the six layers, 16 bytes a vec4).
  EXPECT_EQ(gpuMemory(fig7.highlight).layerBytes, 0u);
  EXPECT_EQ(gpuMemory(fig7.highlight).parameterBytes, 3u * ((2 + 2) + (2 + 3)) * 16);
  // The paper's layout at 20 to 60 control points and 3 configurations, 32x32 layers: < 40 KB.
  Highlight small = fig7.highlight;
  small.layerSize = 32;
  for (auto& c : small.configs) {
    c.color = resampled(c.color, 32, 32);
    c.intensity = resampled(c.intensity, 32, 32);
  }
  EXPECT_LT(gpuMemory(small).totalBytes(), 40u * 1024);
  // Constant layers cost no texture.
  const Document plain = makeDefaultDocument();
  Highlight flat = plain.highlight;
  flat.configs[0].intensity = IntensityLayer(128, 128, 1.f);
  EXPECT_EQ(gpuMemory(flat).layerBytes, 0u);
}

}  // namespace
}  // namespace glint

namespace glint {
namespace {

TEST(EvaluatorLut, ConvergesToTheExactCurveAsKGrows) {
  auto doc = buildRecipe(*exampleRecipe("fig7-trefoil")).value();
  const HighlightEvaluator exact(doc.highlight);
  double previous = 1e9;
  for (int k : {16, 64, 256, 1024}) {
    const HighlightEvaluator lut(doc.highlight, EvaluatorOptions{k});
    ASSERT_EQ(lut.curveLutSize(), k);
    ASSERT_EQ(lut.curveLut().size(), static_cast<std::size_t>(3 * k));
    double worst = 0;
    for (int i = 0; i < 720; ++i) {
      const double theta = kTwoPi * (i + 0.5) / 720;
      const Vec2 p(0.05 * std::cos(theta), 0.05 * std::sin(theta));
      const Vec3 light = glm::normalize(Vec3(0.3, 0.5, 1.0));
      worst = std::max(worst, std::abs(exact.sampleOnPlane(light, p).curveRadius -
                                       lut.sampleOnPlane(light, p).curveRadius));
    }
    EXPECT_LT(worst, previous) << "K = " << k;
    previous = worst;
  }
  EXPECT_LT(previous, 1e-4);
  // At a sample angle the LUT holds the Hermite's value exactly.
  const HighlightEvaluator lut(doc.highlight, EvaluatorOptions{60});
  EXPECT_NEAR(lut.curveLut()[5], doc.highlight.configs[0].points[5].radius, 1e-12);
}

}  // namespace
}  // namespace glint
