#include "glint/server/footprint.h"

#include <gtest/gtest.h>

#include "glint/core/examples.h"
#include "glint/server/tokens.h"

namespace glint::server {
namespace {

Footprint applied(Document& doc, const Op& op) {
  Result<AppliedOp> a = applyOp(doc, op);
  EXPECT_TRUE(a.ok()) << a.error();
  return footprintOf(op, a->inverse);
}

TEST(Footprint, BrushStrokesOverlapOnlyWhereTheirTilesMeet) {
  Document doc = makeDefaultDocument();
  BrushStrokeOp left;
  left.points = {{0.1, 0.1}};
  left.radius = 0.03;
  left.color = {1, 0, 0};  // a stroke that changes no texel (white on white) touches nothing
  BrushStrokeOp right = left;
  right.points = {{0.9, 0.9}};
  BrushStrokeOp nearLeft = left;
  nearLeft.points = {{0.12, 0.1}};
  const Footprint a = applied(doc, left);
  const Footprint b = applied(doc, right);
  const Footprint c = applied(doc, nearLeft);
  EXPECT_FALSE(a.overlaps(b));
  EXPECT_TRUE(a.overlaps(c));
  BrushStrokeOp otherLayer = left;
  otherLayer.layer = LayerKind::Intensity;
  EXPECT_FALSE(a.overlaps(applied(doc, otherLayer)));
}

TEST(Footprint, ShapeOpsShareTheCurves) {
  Document doc = makeDefaultDocument();
  const Footprint scale = applied(doc, ScaleCurveOp{0, 0.9});
  const Footprint edit = applied(doc, EditControlPointOp{0, 3, 0.2, {}, {}});
  EXPECT_TRUE(scale.overlaps(edit));
  EXPECT_FALSE(scale.overlaps(applied(doc, SetDiffuseOp{{0.3, 0.3, 0.3}})));
}

TEST(Footprint, TheConfigurationListOverlapsEverythingThatNamesAConfiguration) {
  Document doc = makeDefaultDocument();
  AddConfigurationOp add;
  add.key = {1, 0, 0.2};
  add.name = "side";
  const Footprint added = applied(doc, add);
  EXPECT_TRUE(added.overlaps(applied(doc, SetKeyDirectionOp{0, {0, 0.2, 1}})));
  BrushStrokeOp brush;
  brush.points = {{0.5, 0.5}};
  EXPECT_TRUE(added.overlaps(applied(doc, brush)));
  EXPECT_FALSE(added.overlaps(applied(doc, SetBackgroundOp{{0.1, 0.1, 0.1}})));
}

TEST(Footprint, ConfigurationFieldsAreSeparate) {
  Document doc = makeDefaultDocument();
  const Footprint key = applied(doc, SetKeyDirectionOp{0, {0, 0.1, 1}});
  EXPECT_FALSE(key.overlaps(applied(doc, RenameConfigurationOp{0, "x"})));
  EXPECT_TRUE(key.overlaps(applied(doc, SetKeyDirectionOp{0, {0.1, 0, 1}})));
}

TEST(Tokens, AreRandomAndComparedByContent) {
  const std::string a = randomToken();
  const std::string b = randomToken();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, b);
  EXPECT_TRUE(constantTimeEqual(a, std::string(a)));
  EXPECT_FALSE(constantTimeEqual(a, b));
  EXPECT_FALSE(constantTimeEqual(a, a.substr(0, 31)));
  EXPECT_FALSE(constantTimeEqual("", a));
  EXPECT_EQ(randomId().size(), 12u);
}

}  // namespace
}  // namespace glint::server
