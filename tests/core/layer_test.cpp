#include <atomic>
#include <cmath>
#include <cstring>
#include <thread>
#include <utility>
#include <vector>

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

// ---- copy-on-write ----------------------------------------------------------------------------

ColorLayer colourRamp(int w, int h) {
  ColorLayer l(w, h, ColorTexel(0));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) l.at(x, y) = ColorTexel(0.25 * x, 0.5 * y, 1.0 / (1 + x + y));
  return l;
}

// The texels' bytes, to compare bit for bit (with no help from Layer).
template <typename Texel>
std::vector<unsigned char> bytesOf(const Layer<Texel>& l) {
  const std::span<const Texel> t = l.texels();
  std::vector<unsigned char> out(t.size_bytes());
  if (!t.empty()) std::memcpy(out.data(), t.data(), t.size_bytes());
  return out;
}

TEST(LayerCopyOnWrite, CopiesShareTheirTexels) {
  const IntensityLayer a = ramp(5, 3);
  const IntensityLayer b = a;
  EXPECT_TRUE(b.sharesStorageWith(a));
  EXPECT_TRUE(a.sharesStorageWith(b));
  EXPECT_EQ(b.texels().data(), a.texels().data());  // the same buffer: nothing was allocated
  IntensityLayer c(1, 1, 0.f);
  c = a;
  EXPECT_TRUE(c.sharesStorageWith(a));
  EXPECT_EQ(c.width(), 5);
  EXPECT_EQ(c.height(), 3);
  const ColorLayer colour = colourRamp(4, 4);
  const ColorLayer colourCopy = colour;
  EXPECT_TRUE(colourCopy.sharesStorageWith(colour));
}

TEST(LayerCopyOnWrite, SeparateLayersAndEmptyOnesShareNothing) {
  const IntensityLayer a(4, 4, 1.f), b(4, 4, 1.f);
  EXPECT_FALSE(a.sharesStorageWith(b));
  const IntensityLayer empty, alsoEmpty = empty;
  EXPECT_FALSE(empty.sharesStorageWith(alsoEmpty));
  EXPECT_FALSE(empty.sharesStorageWith(a));
  EXPECT_TRUE(empty.texels().empty());
}

// Every non-const accessor, each used to write one texel of a copy.
template <typename Texel>
struct Mutator {
  const char* name;
  void (*write)(Layer<Texel>&, Texel);
};
template <typename Texel>
std::vector<Mutator<Texel>> mutators() {
  return {{"at()", [](Layer<Texel>& l, Texel v) { l.at(1, 2) = v; }},
          {"texels()", [](Layer<Texel>& l, Texel v) { l.texels()[2 * l.width() + 1] = v; }},
          {"texels() range", [](Layer<Texel>& l, Texel v) {
             for (Texel& t : l.texels()) t = v;
           }}};
}

template <typename Texel>
void expectWritesDetach(const Layer<Texel>& original, Texel value) {
  const std::vector<unsigned char> before = bytesOf(original);
  for (const Mutator<Texel>& m : mutators<Texel>()) {
    SCOPED_TRACE(m.name);
    // Writing the copy leaves the original alone.
    Layer<Texel> copy = original;
    m.write(copy, value);
    EXPECT_FALSE(copy.sharesStorageWith(original));
    EXPECT_EQ(bytesOf(original), before);
    EXPECT_EQ(copy.at(1, 2), value);
    EXPECT_FALSE(copy == original);
    // Writing the original leaves the copy alone.
    Layer<Texel> writer = original, reader = original;
    m.write(writer, value);
    EXPECT_FALSE(writer.sharesStorageWith(reader));
    EXPECT_TRUE(reader.sharesStorageWith(original));
    EXPECT_EQ(bytesOf(reader), before);
    EXPECT_EQ(std::as_const(writer).at(1, 2), value);
  }
}

TEST(LayerCopyOnWrite, EveryWriteToACopyLeavesTheOriginalBitForBit) {
  expectWritesDetach(ramp(4, 3), 0.125f);
  expectWritesDetach(colourRamp(4, 3), ColorTexel(0.5f, 0.25f, 2.f));
}

TEST(LayerCopyOnWrite, ReadingNeverCopies) {
  const IntensityLayer original = ramp(6, 6);
  IntensityLayer copy = original;
  const IntensityLayer& view = copy;
  float sum = 0;
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 6; ++x) sum += view.at(x, y);
  for (float v : view.texels()) sum += v;
  EXPECT_GT(sum, 0.f);
  EXPECT_FALSE(view.isUniform());
  EXPECT_TRUE(view == original);
  EXPECT_GT(sampleBilinear(view, 0.3, 0.6, HorizontalWrap::Repeat), 0.0);
  EXPECT_TRUE(resampled(view, 6, 6).sharesStorageWith(original));  // same size: the layer itself
  EXPECT_TRUE(copy.sharesStorageWith(original));
}

TEST(LayerCopyOnWrite, AnUnsharedLayerIsWrittenInPlace) {
  IntensityLayer l = ramp(4, 4);
  const float* buffer = std::as_const(l).texels().data();
  l.at(0, 0) = 3.f;
  EXPECT_EQ(std::as_const(l).texels().data(), buffer);
  {
    const IntensityLayer copy = l;  // shared for a while, then gone
    EXPECT_TRUE(copy.sharesStorageWith(l));
  }
  l.texels()[5] = 4.f;  // the only owner again: no copy
  EXPECT_EQ(std::as_const(l).texels().data(), buffer);
  EXPECT_EQ(l.at(1, 1), 4.f);
}

TEST(LayerCopyOnWrite, AssignmentAndMoves) {
  IntensityLayer a = ramp(3, 3);
  const IntensityLayer b(2, 2, 0.5f);
  const IntensityLayer keep = a;
  a = b;
  EXPECT_TRUE(a.sharesStorageWith(b));
  EXPECT_FALSE(a.sharesStorageWith(keep));
  EXPECT_EQ(a.width(), 2);
  EXPECT_EQ(bytesOf(keep), bytesOf(ramp(3, 3)));

  IntensityLayer source = keep;
  IntensityLayer moved = std::move(source);
  EXPECT_TRUE(moved.sharesStorageWith(keep));
  EXPECT_TRUE(source.empty());  // a moved-from layer is 0 x 0
  EXPECT_EQ(source.width(), 0);
  EXPECT_EQ(source.height(), 0);
  EXPECT_TRUE(source.texels().empty());
  IntensityLayer target(5, 5, 1.f);
  target = std::move(moved);
  EXPECT_TRUE(target.sharesStorageWith(keep));
  EXPECT_TRUE(moved.empty());
  EXPECT_TRUE(moved == IntensityLayer());
}

TEST(LayerCopyOnWrite, EqualityComparesContents) {
  const IntensityLayer a = ramp(4, 3);
  IntensityLayer copy = a;
  EXPECT_TRUE(copy == a);  // shared: at once
  copy.at(0, 0) = 0.f;     // detached, the same values (texel (0, 0) of the ramp is 0)
  EXPECT_FALSE(copy.sharesStorageWith(a));
  EXPECT_TRUE(copy == a);  // element by element
  EXPECT_TRUE(ramp(4, 3) == a);
  copy.at(3, 2) = -1.f;
  EXPECT_FALSE(copy == a);
  EXPECT_FALSE(IntensityLayer(2, 3, 1.f) == IntensityLayer(3, 2, 1.f));  // same count, not size
  EXPECT_FALSE(IntensityLayer(2, 2, 1.f) == IntensityLayer(2, 2, 2.f));
  EXPECT_TRUE(IntensityLayer() == IntensityLayer());
  EXPECT_TRUE(colourRamp(3, 3) == colourRamp(3, 3));
  // The one difference from comparing every texel: a layer holding NaN equals its own copies.
  const IntensityLayer withNan(2, 2, NAN);
  const IntensityLayer nanCopy = withNan;
  EXPECT_TRUE(nanCopy == withNan);
  EXPECT_FALSE(IntensityLayer(2, 2, NAN) == withNan);
}

// The threading contract: copies are read on other threads while the original is written.
TEST(LayerCopyOnWrite, CopiesReadOnOtherThreadsWhileTheOriginalIsWritten) {
  IntensityLayer original(64, 64, 0.f);
  constexpr int kRounds = 200;
  std::atomic<int> wrong{0};
  std::vector<std::thread> readers;
  std::vector<IntensityLayer> published;
  published.reserve(kRounds);
  for (int round = 0; round < kRounds; ++round) {
    for (float& v : original.texels()) v = static_cast<float>(round);  // detaches after a copy
    published.push_back(original);
    if (round % 50 == 49) {
      // Hand the last 50 copies to a thread that reads them while the writes go on.
      std::vector<IntensityLayer> batch(published.end() - 50, published.end());
      readers.emplace_back([batch = std::move(batch), &wrong] {
        for (int pass = 0; pass < 20; ++pass)
          for (const IntensityLayer& l : batch) {
            const float first = l.texels()[0];
            for (float v : l.texels())
              if (v != first) ++wrong;
          }
      });
    }
  }
  for (std::thread& t : readers) t.join();
  EXPECT_EQ(wrong.load(), 0);
  for (int round = 0; round < kRounds; ++round)
    ASSERT_EQ(published[round].at(63, 63), static_cast<float>(round));
}

}  // namespace
}  // namespace glint
