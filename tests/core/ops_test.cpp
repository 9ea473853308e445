#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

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

// Applies an op, then its inverse, and checks the document is restored bit for bit (but for
// the version, which counts both).
void expectExactInverse(Document doc, const Op& op) {
  const Document before = doc;
  auto applied = applyOp(doc, op);
  ASSERT_TRUE(applied.ok()) << opKindName(op) << ": " << applied.error();
  EXPECT_EQ(doc.version, before.version + 1);
  auto undone = applyOp(doc, applied->inverse);
  ASSERT_TRUE(undone.ok()) << undone.error();
  doc.version = before.version;
  EXPECT_TRUE(doc == before) << opKindName(op) << " inverse did not restore the document";
}

std::vector<Op> oneOfEachKind() {
  BrushStrokeOp brush;
  brush.config = 1;
  brush.points = {{0.1, 0.2}, {0.5, 0.6}, {0.98, 0.4}};
  brush.color = {0.2, 0.9, 0.1};
  BrushStrokeOp planeBrush = brush;
  planeBrush.space = PaintSpace::Plane;
  planeBrush.layer = LayerKind::Intensity;
  planeBrush.points = {{0.0, 0.0}, {0.1, 0.05}};
  planeBrush.eraser = true;
  GradientOp grad;
  grad.config = 2;
  grad.kind = GradientKind::Angular;
  grad.start = {0.5, 0.5};
  grad.end = {1, 0.5};
  grad.stops = {{0, {1, 0, 0}}, {0.5, {0, 1, 0}}, {1, {0, 0, 1}}};
  GradientOp planeGrad = grad;
  planeGrad.space = PaintSpace::Plane;
  planeGrad.kind = GradientKind::Radial;
  planeGrad.layer = LayerKind::Intensity;
  planeGrad.start = {0, 0};
  planeGrad.end = {0.2, 0};
  SetLayerOp setLayer;
  setLayer.config = 0;
  setLayer.layer = LayerKind::Intensity;
  setLayer.width = 7;
  setLayer.height = 5;
  for (int i = 0; i < 35; ++i) setLayer.pixels.push_back(static_cast<float>(i) / 35.f);
  RestoreTilesOp tiles;
  tiles.config = 0;
  tiles.layer = LayerKind::Intensity;
  tiles.tiles = {{1, 2, std::vector<float>(256, 0.5f)}};
  std::vector<Vec2> stroke;
  for (int i = 0; i < 100; ++i)
    stroke.push_back({0.2 * std::cos(kTwoPi * i / 100), 0.3 * std::sin(kTwoPi * i / 100)});
  std::vector<Vec2> arcStroke;
  for (int i = 0; i <= 20; ++i)
    arcStroke.push_back({0.4 * std::cos(0.2 + 0.05 * i), 0.4 * std::sin(0.2 + 0.05 * i)});
  SetCurvesOp curves;
  curves.angles = uniformAngles(8);
  curves.points.assign(3, circlePoints(8, 0.15));
  // A whole other document's content (one configuration, other angles, another layer size).
  const Document other = makeDefaultDocument();
  SetDocumentOp setDocument{"another look", other.scene, other.highlight};
  setDocument.scene.mesh = "vase";
  return {
      SketchFitOp{0, stroke, std::nullopt, true},
      SketchFitOp{1, arcStroke, AngleArc{0.2, 1.2}, false},
      EditControlPointOp{2, 5, 0.4, std::nullopt, -0.3},
      ScaleCurveOp{1, 0.5},
      ResampleCurveOp{17},
      curves,
      brush,
      planeBrush,
      grad,
      planeGrad,
      FilterOp{0, FilterKind::Gain, 1.7},
      FilterOp{1, FilterKind::Gamma, 2.2},
      FilterOp{2, FilterKind::Blur, 2.5},
      setLayer,
      tiles,
      AddConfigurationOp{-1, {0.5, 0.5, 0.7}, "diagonal", std::nullopt, std::nullopt},
      AddConfigurationOp{0, {-1, 0, 0.2}, "back", std::nullopt, std::nullopt},
      RemoveConfigurationOp{1},
      RemoveConfigurationOp{0},
      SelectConfigurationOp{2},
      SetKeyDirectionOp{0, {0.1, 0.1, 1}},
      SetParameterisationOp{1, Parameterisation::Cartesian},
      RenameConfigurationOp{0, "front"},
      SetDiffuseOp{{0.5, 0.1, 0.1}},
      SetLightsOp{{{{1, 1, 1}, {1, 0.5, 0.2}}, {{-1, 0, 1}, {0.2, 0.2, 1}}}},
      SetMeshOp{"torus"},
      SetCameraOp{{30, 20, 4, 35}},
      SetBackgroundOp{{0.2, 0.2, 0.2}},
      SetTangentRotationOp{30},
      setDocument,
  };
}

TEST(Ops, EveryKindHasAnExactInverse) {
  const Document doc = fig7();
  for (const Op& op : oneOfEachKind()) expectExactInverse(doc, op);
}

TEST(Ops, EffectsReproduceEveryKindWithoutFittingOrPainting) {
  const Document doc = fig7();
  for (const Op& op : oneOfEachKind()) {
    Document after = doc;
    auto applied = applyOp(after, op);
    ASSERT_TRUE(applied.ok()) << opKindName(op) << ": " << applied.error();
    const Op effect = effectOf(after, op, applied->inverse);
    // A mirror implements only kinds that set data (edit-control-point sets its fields).
    EXPECT_FALSE(std::holds_alternative<SketchFitOp>(effect) ||
                 std::holds_alternative<BrushStrokeOp>(effect) ||
                 std::holds_alternative<GradientOp>(effect) ||
                 std::holds_alternative<FilterOp>(effect) ||
                 std::holds_alternative<SetLayerOp>(effect) ||
                 std::holds_alternative<ScaleCurveOp>(effect) ||
                 std::holds_alternative<ResampleCurveOp>(effect))
        << opKindName(op) << " -> " << opKindName(effect);
    Document mirrored = doc;
    ASSERT_TRUE(applyOp(mirrored, effect).ok()) << opKindName(op);
    EXPECT_TRUE(mirrored == after) << opKindName(op) << "'s effect differs from the op";
  }
}

// A 1 x 1 set-layer (the studio's Clear and Fill) sets every texel to its one pixel: it is its
// own effect, a few bytes, not every tile of the layer (16 MiB of a 1024^2 colour layer).
TEST(Ops, AUniformSetLayerIsItsOwnEffect) {
  const Document doc = fig7();
  for (LayerKind layer : {LayerKind::Color, LayerKind::Intensity}) {
    SetLayerOp set;
    set.config = 1;
    set.layer = layer;
    set.width = set.height = 1;
    set.pixels = layer == LayerKind::Color ? std::vector<float>{0.2f, 0.4f, 0.6f}
                                           : std::vector<float>{0.35f};
    Document after = doc;
    auto applied = applyOp(after, Op(set));
    ASSERT_TRUE(applied.ok()) << applied.error();
    const Op effect = effectOf(after, Op(set), applied->inverse);
    const auto* same = std::get_if<SetLayerOp>(&effect);
    ASSERT_NE(same, nullptr) << opKindName(effect);
    EXPECT_EQ(same->width, 1);
    Document mirrored = doc;
    ASSERT_TRUE(applyOp(mirrored, effect).ok());
    EXPECT_TRUE(mirrored == after);
    const Configuration& c = after.highlight.configs[1];
    EXPECT_TRUE(layer == LayerKind::Color ? c.color.isUniform() : c.intensity.isUniform());
    if (layer == LayerKind::Color)
      EXPECT_EQ(c.color.at(77, 5), glm::vec3(0.2f, 0.4f, 0.6f));
    else
      EXPECT_EQ(c.intensity.at(77, 5), 0.35f);
  }
}

// Restoring a version (the server's POST .../versions/{v}/restore) is one set-document: the
// document's content becomes the version's, its name and version count stay, and its inverse is
// one set-document back to exactly what it replaced.
TEST(Ops, SetDocumentSetsEveryFieldButTheNameAndUndoesInOneStep) {
  Document doc = fig7();
  doc.name = "kept";
  doc.version = 41;
  const Document before = doc;
  Document earlier = makeDefaultDocument();
  earlier.description = "approved for shot 12";
  earlier.scene.background = {1, 1, 1};
  const SetDocumentOp op{earlier.description, earlier.scene, earlier.highlight};
  auto applied = applyOp(doc, Op(op));
  ASSERT_TRUE(applied.ok()) << applied.error();
  EXPECT_EQ(doc.name, "kept");
  EXPECT_EQ(doc.version, 42u);
  EXPECT_EQ(doc.description, earlier.description);
  EXPECT_TRUE(doc.scene == earlier.scene);
  EXPECT_TRUE(doc.highlight == earlier.highlight);
  EXPECT_TRUE(effectOf(doc, Op(op), applied->inverse) == Op(op));
  const auto* inverse = std::get_if<SetDocumentOp>(&applied->inverse);
  ASSERT_NE(inverse, nullptr);
  ASSERT_TRUE(applyOp(doc, applied->inverse).ok());
  doc.version = before.version;
  EXPECT_TRUE(doc == before);
}

TEST(Ops, ASetDocumentIsValidatedAsADocumentIsWithPointersIntoTheOp) {
  const Document doc = fig7();
  SetDocumentOp op{"", doc.scene, doc.highlight};
  op.highlight.configs[1].points[2].radius = -1;
  op.scene.lights.clear();
  op.highlight.selected = 9;
  std::vector<Problem> problems = validateOp(doc, Op(op));
  std::set<std::string> pointers;
  for (const Problem& p : problems) pointers.insert(p.pointer);
  EXPECT_TRUE(pointers.count("/highlight/configs/1/points/2/radius")) << problems.size();
  EXPECT_TRUE(pointers.count("/scene/lights"));
  EXPECT_TRUE(pointers.count("/highlight/selected"));
  Document unchanged = doc;
  EXPECT_FALSE(applyOp(unchanged, Op(op)).ok());
  EXPECT_TRUE(unchanged == doc);
}

TEST(Ops, KindNamesAreUniqueAndStable) {
  std::set<std::string> names;
  for (const Op& op : oneOfEachKind()) names.insert(opKindName(op));
  EXPECT_EQ(names.size(), std::variant_size_v<Op>);
  EXPECT_STREQ(opKindName(Op{SketchFitOp{}}), "sketch-fit");
  EXPECT_STREQ(opKindName(Op{BrushStrokeOp{}}), "brush-stroke");
}

TEST(Ops, RandomSequencesUndoAndRedoExactly) {
  // The server's undo (per author, session.cpp) rests on this: each op's inverse restores the
  // document exactly, and the inverse of that undo is a redo that restores the op's result (a
  // sketch-fit is restored, not re-run).
  std::mt19937 rng(31);
  const auto ops = oneOfEachKind();
  for (int trial = 0; trial < 20; ++trial) {
    Document doc = fig7();
    std::vector<Document> states{doc};
    std::vector<Op> undo;
    for (int i = 0; i < 12; ++i) {
      const Op& op = ops[rng() % ops.size()];
      Result<AppliedOp> applied = applyOp(doc, op);
      if (!applied) continue;
      undo.push_back(applied->inverse);
      states.push_back(doc);
    }
    // Undo everything, checking each intermediate state, then redo everything.
    std::vector<Op> redo;
    for (std::size_t i = states.size() - 1; i > 0; --i) {
      Result<AppliedOp> undone = applyOp(doc, undo.back());
      ASSERT_TRUE(undone.ok()) << "undo step " << i << ": " << undone.error();
      undo.pop_back();
      redo.push_back(undone->inverse);
      Document expected = states[i - 1];
      expected.version = doc.version;
      ASSERT_TRUE(doc == expected) << "undo step " << i;
    }
    for (std::size_t i = 1; i < states.size(); ++i) {
      Result<AppliedOp> redone = applyOp(doc, redo.back());
      ASSERT_TRUE(redone.ok()) << "redo step " << i << ": " << redone.error();
      redo.pop_back();
      Document expected = states[i];
      expected.version = doc.version;
      ASSERT_TRUE(doc == expected) << "redo step " << i;
    }
  }
}

TEST(Ops, ApplyingIsDeterministic) {
  for (const Op& op : oneOfEachKind()) {
    Document a = fig7(), b = fig7();
    ASSERT_TRUE(applyOp(a, op).ok());
    ASSERT_TRUE(applyOp(b, op).ok());
    EXPECT_TRUE(a == b) << opKindName(op);
  }
}

TEST(Ops, InvalidOpsNamePointersAndLeaveTheDocumentAlone) {
  const Document original = fig7();
  struct Case {
    Op op;
    std::string pointer;
  };
  BrushStrokeOp nanBrush;
  nanBrush.points = {{0.1, 0.1}, {NAN, 0.2}};
  GradientOp noStops;
  GradientOp unsorted;
  unsorted.stops = {{0.5, {1, 1, 1}}, {0.2, {0, 0, 0}}};
  GradientOp degenerate;
  degenerate.stops = {{0, {1, 1, 1}}};
  degenerate.end = degenerate.start;
  SetLayerOp wrongSize;
  wrongSize.width = 4;
  wrongSize.height = 4;
  wrongSize.pixels.assign(10, 0.f);
  RestoreTilesOp badTile;
  badTile.tiles = {{99, 0, {}}};
  const std::vector<Case> cases = {
      {SketchFitOp{7, {{0, 0}, {1, 1}, {1, 0}}, std::nullopt, true}, "/config"},
      {SketchFitOp{0, {{0, 0}, {1, 1}}, std::nullopt, true}, "/points"},
      {SketchFitOp{0, {{0.1, 0}, {0, 0.1}, {INFINITY, 0}}, std::nullopt, true}, "/points/2"},
      {EditControlPointOp{0, 60, 0.2, {}, {}}, "/index"},
      {EditControlPointOp{0, 1, -0.2, {}, {}}, "/radius"},
      {EditControlPointOp{0, 1, {}, {}, {}}, ""},
      {ScaleCurveOp{0, 0}, "/factor"},
      {ScaleCurveOp{0, NAN}, "/factor"},
      {ResampleCurveOp{2}, "/count"},
      {SetCurvesOp{{0.1, 0.05, 1}, {}}, "/angles/1"},
      {nanBrush, "/points/1"},
      {noStops, "/stops"},
      {unsorted, "/stops/1/position"},
      {degenerate, "/end"},
      {FilterOp{0, FilterKind::Gamma, 0}, "/amount"},
      {wrongSize, "/data"},
      {badTile, "/tiles/0"},
      {AddConfigurationOp{-1, {0, 0, 1}, "dup", {}, {}}, "/key"},
      {AddConfigurationOp{-1, {0, 0, -1}, "under", {}, {}}, "/key"},
      {RemoveConfigurationOp{3}, "/index"},
      {SetKeyDirectionOp{1, {0, 0, 0}}, "/key"},
      {SetLightsOp{{}}, "/lights"},
      {SetLightsOp{{{{0, 0, 0}, {1, 1, 1}}}}, "/lights/0/direction"},
      {SetMeshOp{"../etc/passwd"}, "/mesh"},
      {SetCameraOp{{0, 95, 3, 40}}, "/camera/pitch"},
      {SetDiffuseOp{{-1, 0, 0}}, "/color/0"},
      {SetTangentRotationOp{400}, "/degrees"},
  };
  for (const Case& c : cases) {
    Document doc = original;
    auto applied = applyOp(doc, c.op);
    ASSERT_FALSE(applied.ok()) << opKindName(c.op) << " should fail at " << c.pointer;
    EXPECT_EQ(applied.problems()[0].pointer, c.pointer)
        << opKindName(c.op) << ": " << applied.error();
    EXPECT_TRUE(doc == original);
  }
}

TEST(Ops, RemovingTheLastConfigurationIsRefused) {
  Document doc = makeDefaultDocument();
  auto r = applyOp(doc, RemoveConfigurationOp{0});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("only configuration"), std::string::npos);
}

TEST(Ops, AddedConfigurationReplicatesTheSelectedOne) {
  Document doc = fig7();
  ASSERT_TRUE(applyOp(doc, SelectConfigurationOp{1}).ok());
  ASSERT_TRUE(applyOp(doc, AddConfigurationOp{-1, {0.5, 0, 0.5}, "new", {}, {}}).ok());
  const Configuration& added = doc.highlight.configs.back();
  EXPECT_EQ(added.points, doc.highlight.configs[1].points);
  EXPECT_EQ(added.color, doc.highlight.configs[1].color);
  EXPECT_NEAR(added.key.x, std::sqrt(0.5), 1e-12);  // stored normalised
  EXPECT_EQ(doc.highlight.selected, 1);
}

TEST(Ops, BrushTouchesOnlyTexelsNearTheStroke) {
  Document doc = fig7();
  BrushStrokeOp b;
  b.config = 0;
  b.layer = LayerKind::Intensity;
  b.points = {{0.5, 0.5}};
  b.radius = 0.05;
  b.hardness = 1;
  b.value = 0.0;
  const IntensityLayer before = doc.highlight.configs[0].intensity;
  auto applied = applyOp(doc, b);
  ASSERT_TRUE(applied.ok());
  const IntensityLayer& after = doc.highlight.configs[0].intensity;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) {
      const double d = std::hypot((x + 0.5) / 128 - 0.5, (y + 0.5) / 128 - 0.5);
      if (d < 0.045) {
        EXPECT_EQ(after.at(x, y), 0.f);
      }
      if (d > 0.055) {
        EXPECT_EQ(after.at(x, y), before.at(x, y));
      }
    }
  // The inverse saved only the tiles it touched, not the whole layer.
  const auto& inverse = std::get<RestoreTilesOp>(applied->inverse);
  EXPECT_LE(inverse.tiles.size(), 4u);
}

TEST(Ops, BrushStrokeReachingFarOutsideTheLayerPaintsItsPartInside) {
  // Found by fuzz_op: any finite point is valid, and the texel bounds of a segment to 1e10 did
  // not fit an int (undefined; on x86 the segment painted nothing).
  Document doc = fig7();
  BrushStrokeOp b;
  b.config = 0;
  b.layer = LayerKind::Intensity;
  b.points = {{0.5, 0.5}, {1e10, 0.5}, {1e10, -1e300}};
  b.radius = 0.02;
  b.hardness = 1;
  b.value = 0.25;
  ASSERT_TRUE(applyOp(doc, b).ok());
  const IntensityLayer& after = doc.highlight.configs[0].intensity;
  for (int x : {64, 100, 127}) EXPECT_NEAR(after.at(x, 63), 0.25f, 1e-6) << "x = " << x;
}

TEST(Ops, BrushWrapsAroundThePolarSeam) {
  Document doc = fig7();  // polar layers
  BrushStrokeOp b;
  b.config = 0;
  b.layer = LayerKind::Intensity;
  b.points = {{0.001, 0.5}};
  b.radius = 0.03;
  b.hardness = 1;
  b.value = 0;
  ASSERT_TRUE(applyOp(doc, b).ok());
  EXPECT_EQ(doc.highlight.configs[0].intensity.at(127, 64), 0.f);  // across the seam
}

TEST(Ops, LinearGradientRunsBetweenItsStops) {
  Document doc = makeDefaultDocument();
  GradientOp g;
  g.layer = LayerKind::Color;
  g.start = {0, 0};
  g.end = {1, 0};
  g.stops = {{0, {0, 0, 0}}, {1, {1, 0.5, 0}}};
  ASSERT_TRUE(applyOp(doc, g).ok());
  const auto& c = doc.highlight.configs[0].color;
  EXPECT_NEAR(c.at(0, 10).x, 0.5 / 128, 1e-6);
  EXPECT_NEAR(c.at(64, 10).x, 64.5 / 128, 1e-6);
  EXPECT_NEAR(c.at(64, 10).y, 0.5 * 64.5 / 128, 1e-6);
}

TEST(Ops, FiltersChangeTheIntensityLayer) {
  Document doc = makeDefaultDocument();
  const float centre = doc.highlight.configs[0].intensity.at(0, 10);
  ASSERT_TRUE(applyOp(doc, FilterOp{0, FilterKind::Gain, 0.5}).ok());
  EXPECT_FLOAT_EQ(doc.highlight.configs[0].intensity.at(0, 10), centre * 0.5f);
  ASSERT_TRUE(applyOp(doc, FilterOp{0, FilterKind::Gamma, 2}).ok());
  EXPECT_NEAR(doc.highlight.configs[0].intensity.at(0, 10), centre * 0.5 * centre * 0.5, 1e-6);
  // Blur keeps a constant layer constant and smooths a step.
  Document flat = makeDefaultDocument();
  flat.highlight.configs[0].intensity = IntensityLayer(128, 128, 0.5f);
  ASSERT_TRUE(applyOp(flat, FilterOp{0, FilterKind::Blur, 3}).ok());
  EXPECT_NEAR(flat.highlight.configs[0].intensity.at(40, 40), 0.5, 1e-6);
}

TEST(Ops, SketchFitReportsTheFit) {
  Document doc = fig7();
  std::vector<Vec2> stroke;
  for (int i = 0; i < 200; ++i)
    stroke.push_back({0.2 * std::cos(kTwoPi * i / 200), 0.2 * std::sin(kTwoPi * i / 200)});
  auto applied = applyOp(doc, SketchFitOp{0, stroke, std::nullopt, true});
  ASSERT_TRUE(applied.ok());
  ASSERT_TRUE(applied->fit.has_value());
  EXPECT_LT(applied->fit->rms, 1e-3);
  EXPECT_NEAR(doc.highlight.configs[0].points[7].radius, 0.2, 1e-3);
  // The other configurations are untouched.
  EXPECT_EQ(doc.highlight.configs[1].points, fig7().highlight.configs[1].points);
}

TEST(Ops, ResultingDocumentsStayValid) {
  for (const Op& op : oneOfEachKind()) {
    Document doc = fig7();
    ASSERT_TRUE(applyOp(doc, op).ok());
    const auto problems = validateDocument(doc);
    EXPECT_TRUE(problems.empty()) << opKindName(op) << ": " << problems[0].toString();
  }
}

}  // namespace
}  // namespace glint
