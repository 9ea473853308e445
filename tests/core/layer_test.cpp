#include <cmath>

#include <gtest/gtest.h>

#include "glint/core/layer.h"

namespace glint {
namespace {

IntensityLayer ramp(int w, int h) {
  IntensityLayer l(w, h, 0.f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) l.at(x, y) = static_cast<float>(x + 10 * y);
  return l;
}

TEST(Layer, TexelCentresReturnTexelsExactly) {
  const IntensityLayer l = ramp(4, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x)
      EXPECT_DOUBLE_EQ(sampleBilinear(l, (x + 0.5) / 4, (y + 0.5) / 3, HorizontalWrap::Clamp),
                       x + 10 * y);
}

TEST(Layer, BilinearBetweenTexels) {
  const IntensityLayer l = ramp(4, 3);
  // Halfway between texel (1, 0) and (2, 1).
  EXPECT_DOUBLE_EQ(sampleBilinear(l, 2.0 / 4, 1.0 / 3, HorizontalWrap::Clamp), 1.5 + 5);
}

TEST(Layer, ClampAndRepeatAtTheEdges) {
  const IntensityLayer l = ramp(4, 1);
  EXPECT_DOUBLE_EQ(sampleBilinear(l, 0.0, 0.5, HorizontalWrap::Clamp), 0.0);
  EXPECT_DOUBLE_EQ(sampleBilinear(l, 1.0, 0.5, HorizontalWrap::Clamp), 3.0);
  // Repeat: at a = 0 we are halfway between the last texel (3) and the first (0).
  EXPECT_DOUBLE_EQ(sampleBilinear(l, 0.0, 0.5, HorizontalWrap::Repeat), 1.5);
  EXPECT_DOUBLE_EQ(sampleBilinear(l, 1.0, 0.5, HorizontalWrap::Repeat), 1.5);
  EXPECT_DOUBLE_EQ(sampleBilinear(l, 2.125, 0.5, HorizontalWrap::Repeat), 0.0);
  EXPECT_DOUBLE_EQ(sampleBilinear(l, -0.875, 0.5, HorizontalWrap::Repeat), 0.0);
}

TEST(Layer, NonFiniteCoordinatesStayFinite) {
  const IntensityLayer l = ramp(4, 4);
  EXPECT_TRUE(std::isfinite(sampleBilinear(l, NAN, 0.5, HorizontalWrap::Repeat)));
  EXPECT_TRUE(std::isfinite(sampleBilinear(l, 1e300, -1e300, HorizontalWrap::Repeat)));
}

TEST(Layer, ColourLayersSampleEachChannel) {
  ColorLayer l(2, 1, {0, 0, 0});
  l.at(1, 0) = {1, 0.5f, 0.25f};
  const Rgb c = sampleBilinear(l, 0.5, 0.5, HorizontalWrap::Clamp);
  EXPECT_DOUBLE_EQ(c.x, 0.5);
  EXPECT_DOUBLE_EQ(c.y, 0.25);
  EXPECT_DOUBLE_EQ(c.z, 0.125);
}

TEST(Layer, UniformDetection) {
  IntensityLayer l(8, 8, 0.5f);
  EXPECT_TRUE(l.isUniform());
  l.at(7, 7) = 0.25f;
  EXPECT_FALSE(l.isUniform());
}

TEST(Layer, ResamplingKeepsAConstantAndARamp) {
  const IntensityLayer c(3, 5, 0.75f);
  const IntensityLayer r = resampled(c, 16, 16);
  EXPECT_EQ(r.width(), 16);
  EXPECT_TRUE(r.isUniform());
  EXPECT_FLOAT_EQ(r.at(3, 3), 0.75f);
  const IntensityLayer up = resampled(ramp(4, 1), 8, 1);
  EXPECT_FLOAT_EQ(up.at(0, 0), 0.0f);   // clamped at the edge
  EXPECT_FLOAT_EQ(up.at(3, 0), 1.25f);  // between texels 1 and 2
}

}  // namespace
}  // namespace glint
