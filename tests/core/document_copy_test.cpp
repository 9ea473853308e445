// Copying a Document shares every layer's texels (copy-on-write, layer.h); an op applied to the
// copy gives a buffer of its own only to the layer it writes, and never changes the original.
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/ops.h"
#include "glint/core/validate.h"

namespace glint {
namespace {

Document fig7() {
  auto doc = buildRecipe(*exampleRecipe("fig7-trefoil"));
  EXPECT_TRUE(doc.ok()) << doc.error();
  return doc.value();
}

// Every layer's bytes, in order (colour, intensity per configuration): a deep record to compare
// bit for bit, independent of Layer's sharing and of its operator==.
std::vector<std::vector<unsigned char>> layerBytes(const Document& d) {
  std::vector<std::vector<unsigned char>> out;
  const auto add = [&](auto texels) {
    std::vector<unsigned char>& b = out.emplace_back(texels.size_bytes());
    if (!texels.empty()) std::memcpy(b.data(), texels.data(), texels.size_bytes());
  };
  for (const Configuration& c : d.highlight.configs) {
    add(c.color.texels());
    add(c.intensity.texels());
  }
  return out;
}

// Which layers of `b` share storage with the same layer of `a`, as "c0 i0 c1 i1 ...": 1 shared.
std::string sharing(const Document& a, const Document& b) {
  std::string s;
  for (std::size_t k = 0; k < a.highlight.configs.size(); ++k) {
    const Configuration& x = a.highlight.configs[k];
    const Configuration& y = b.highlight.configs[k];
    s += x.color.sharesStorageWith(y.color) ? '1' : '0';
    s += x.intensity.sharesStorageWith(y.intensity) ? '1' : '0';
  }
  return s;
}

TEST(DocumentCopy, SharesEveryLayer) {
  const Document doc = fig7();
  const Document copy = doc;
  ASSERT_EQ(doc.highlight.configs.size(), 3u);
  EXPECT_EQ(sharing(doc, copy), "111111");
  EXPECT_TRUE(copy == doc);
}

TEST(DocumentCopy, ABrushStrokeOnTheCopyDetachesOnlyThePaintedLayer) {
  const Document doc = fig7();
  const auto before = layerBytes(doc);
  Document copy = doc;
  BrushStrokeOp b;
  b.config = 1;
  b.layer = LayerKind::Intensity;
  b.points = {{0.4, 0.4}, {0.45, 0.42}};
  b.radius = 0.02;
  b.value = 0.0;
  auto applied = applyOp(copy, b);
  ASSERT_TRUE(applied.ok()) << applied.error();
  EXPECT_EQ(sharing(doc, copy), "111011");
  EXPECT_EQ(layerBytes(doc), before);  // the original, bit for bit
  EXPECT_FALSE(copy.highlight.configs[1].intensity == doc.highlight.configs[1].intensity);
  EXPECT_EQ(copy.version, doc.version + 1);
  // Undo on the copy: the same texels as the original again (in a buffer of its own).
  ASSERT_TRUE(applyOp(copy, applied->inverse).ok());
  copy.version = doc.version;
  EXPECT_TRUE(copy == doc);
  EXPECT_EQ(layerBytes(copy), before);
  EXPECT_EQ(sharing(doc, copy), "111011");
}

TEST(DocumentCopy, EveryOpWritesOnlyTheLayersItChanges) {
  const Document doc = fig7();
  const auto before = layerBytes(doc);

  BrushStrokeOp colourBrush;
  colourBrush.config = 0;
  colourBrush.points = {{0.2, 0.7}, {0.6, 0.3}};
  colourBrush.color = {0.9, 0.1, 0.3};
  BrushStrokeOp outside = colourBrush;  // finite and valid, but covers no texel
  outside.points = {{5, 5}, {6, 5}};
  GradientOp gradient;
  gradient.config = 2;
  gradient.kind = GradientKind::Radial;
  gradient.start = {0.5, 0.5};
  gradient.end = {0.9, 0.5};
  gradient.stops = {{0, {1, 1, 1}}, {1, {0.1, 0.2, 0.3}}};
  SetLayerOp setLayer;
  setLayer.config = 1;
  setLayer.layer = LayerKind::Color;
  setLayer.width = 2;
  setLayer.height = 2;
  setLayer.pixels = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  RestoreTilesOp restore{2, LayerKind::Intensity, {}};
  restore.tiles.push_back({1, 0, std::vector<float>(kTileSize * kTileSize, 0.25f)});
  EditControlPointOp edit;
  edit.config = 1;
  edit.index = 2;
  edit.radius = 0.4;

  const std::vector<std::pair<Op, std::string>> cases = {
      {colourBrush, "011111"},
      {outside, "111111"},
      {gradient, "111101"},
      {FilterOp{1, FilterKind::Gain, 0.5}, "111011"},
      {FilterOp{1, FilterKind::Gamma, 2}, "111011"},
      {FilterOp{0, FilterKind::Blur, 2}, "101111"},
      {FilterOp{0, FilterKind::Blur, 0}, "111111"},  // sigma 0: no change
      {setLayer, "110111"},
      {restore, "111110"},
      {RestoreTilesOp{0, LayerKind::Color, {}}, "111111"},
      {edit, "111111"},
      {SetParameterisationOp{0, Parameterisation::Cartesian}, "111111"},
      {RenameConfigurationOp{2, "renamed"}, "111111"},
      {SetDiffuseOp{{0.3, 0.2, 0.1}}, "111111"},
  };
  for (const auto& [op, expected] : cases) {
    SCOPED_TRACE(opKindName(op));
    Document copy = doc;
    auto applied = applyOp(copy, op);
    ASSERT_TRUE(applied.ok()) << applied.error();
    EXPECT_EQ(sharing(doc, copy), expected);
    EXPECT_EQ(layerBytes(doc), before);
    EXPECT_TRUE(validateDocument(copy).empty());
    // And undo restores the original's texels exactly.
    ASSERT_TRUE(applyOp(copy, applied->inverse).ok());
    EXPECT_EQ(layerBytes(copy), before);
  }
}

TEST(DocumentCopy, ReadersNeverDetach) {
  const Document doc = fig7();
  Document copy = doc;
  // The reference evaluator and validation read through const references only.
  const HighlightEvaluator evaluator(copy.highlight);
  double sum = 0;
  for (int i = 0; i < 32; ++i)
    for (int j = 0; j < 32; ++j) {
      const Vec2 p((i - 15.5) / 20, (j - 15.5) / 20);
      const HighlightSample s = evaluator.sampleOnPlane(Vec3(0.2, 0.1, 1), p);
      sum += s.intensity + s.color.x;
    }
  EXPECT_GT(sum, 0);
  EXPECT_TRUE(validateDocument(copy).empty());
  EXPECT_TRUE(copy == doc);
  EXPECT_EQ(sharing(doc, copy), "111111");
}

TEST(DocumentCopy, ACopyKeepsItsTexelsWhenTheOriginalIsPaintedAfterwards) {
  Document doc = fig7();
  const Document snapshot = doc;  // what the server hands to renderers and REST readers
  const auto before = layerBytes(snapshot);
  BrushStrokeOp b;
  b.config = 2;
  b.layer = LayerKind::Color;
  b.points = {{0.5, 0.5}};
  b.radius = 0.1;
  b.color = {0, 0, 1};
  ASSERT_TRUE(applyOp(doc, b).ok());
  EXPECT_EQ(layerBytes(snapshot), before);
  EXPECT_EQ(sharing(snapshot, doc), "111101");
}

}  // namespace
}  // namespace glint
