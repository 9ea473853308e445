#include "glint/core/examples.h"

#include <cmath>

namespace glint {

namespace {

// Linear-RGB colours used by the paper's figures.
constexpr Rgb kGreen{0.05, 0.85, 0.08};
constexpr Rgb kBlue{0.08, 0.2, 1.0};
constexpr Rgb kRed{1.0, 0.07, 0.04};
constexpr Rgb kWhite{1, 1, 1};

constexpr Vec3 kNormalKey{0, 0, 1};
constexpr Vec3 kTangentKey{1, 0, 0};
constexpr Vec3 kBitangentKey{0, 1, 0};

// A sketched stroke in plane coordinates: r(theta) sampled at `count` angles.
template <typename RadiusOf>
std::vector<Vec2> polarStroke(int count, RadiusOf radiusOf) {
  std::vector<Vec2> pts;
  for (int i = 0; i < count; ++i) {
    const double theta = kTwoPi * i / count;
    const double r = radiusOf(theta);
    // Rounded to 1e-5 (a hundredth of a pixel on a 1000-pixel plane) so the files stay readable.
    pts.push_back(
        {std::round(r * std::cos(theta) * 1e5) / 1e5, std::round(r * std::sin(theta) * 1e5) / 1e5});
  }
  return pts;
}

std::vector<Vec2> trefoilStroke(double size) {
  return polarStroke(360, [&](double t) { return size * (0.62 + 0.38 * std::cos(3 * t)); });
}

std::vector<Vec2> circleStroke(double radius) {
  return polarStroke(180, [&](double) { return radius; });
}

std::vector<Vec2> rectangleStroke(double halfWidth, double halfHeight) {
  return {{halfWidth, -halfHeight},
          {halfWidth, halfHeight},
          {-halfWidth, halfHeight},
          {-halfWidth, -halfHeight}};
}

// An arc of points in layer space, for brush strokes.
std::vector<Vec2> arcPoints(Vec2 centre, double radius, double fromDeg, double toDeg, int count) {
  std::vector<Vec2> pts;
  for (int i = 0; i < count; ++i) {
    const double a = (fromDeg + (toDeg - fromDeg) * i / (count - 1)) * kPi / 180.0;
    pts.push_back(centre + radius * Vec2(std::cos(a), std::sin(a)));
  }
  return pts;
}

Document baseDocument(std::string name, std::string description, int angleCount) {
  Document doc;
  doc.name = std::move(name);
  doc.description = std::move(description);
  doc.highlight.angles = uniformAngles(angleCount);
  doc.scene.lights = {DirectionalLight{{0.35, 0.55, 1.0}, {1, 1, 1}}};
  return doc;
}

void addCanonicalConfigs(Document& doc, Parameterisation p) {
  const int n = static_cast<int>(doc.highlight.angles.size());
  for (auto [name, key] : {std::pair{"normal", kNormalKey}, std::pair{"tangent", kTangentKey},
                           std::pair{"bitangent", kBitangentKey}}) {
    Configuration c = makeConfiguration(name, key, n, 0.3, kDefaultLayerSize, kWhite, 1.0);
    c.parameterisation = p;
    doc.highlight.configs.push_back(std::move(c));
  }
}

GradientOp gradient(int config, LayerKind layer, GradientKind kind, Vec2 start, Vec2 end,
                    std::vector<GradientStop> stops) {
  GradientOp g;
  g.config = config;
  g.layer = layer;
  g.kind = kind;
  g.start = start;
  g.end = end;
  g.stops = std::move(stops);
  return g;
}

GradientStop grey(double position, double value) {
  return {position, Rgb(value)};
}

BrushStrokeOp brush(int config, LayerKind layer, std::vector<Vec2> points, double radius,
                    double value) {
  BrushStrokeOp b;
  b.config = config;
  b.layer = layer;
  b.points = std::move(points);
  b.radius = radius;
  b.hardness = 0.75;
  b.value = value;
  b.color = Rgb(value);
  return b;
}

// Polar layers: a = angle, b = normalised radius, so a gradient from b = 0 to b = 1 runs from the
// centre of the highlight to its outline.
constexpr Vec2 kPolarCentre{0, 0};
constexpr Vec2 kPolarOutline{0, 1};

ExampleRecipe fig7Trefoil() {
  ExampleRecipe r{"fig7-trefoil",
                  baseDocument("Figure 7: trefoil",
                               "Trefoil highlight: green at normal incidence, blue toward the "
                               "tangent, red toward the bitangent, larger at the tangent keys.",
                               60),
                  {}};
  addCanonicalConfigs(r.base, Parameterisation::Polar);
  const Rgb colors[3] = {kGreen, kBlue, kRed};
  const double sizes[3] = {0.24, 0.36, 0.36};
  for (int k = 0; k < 3; ++k) {
    r.ops.push_back(SketchFitOp{k, trefoilStroke(sizes[k]), std::nullopt, true});
    r.ops.push_back(gradient(k, LayerKind::Color, GradientKind::Linear, kPolarCentre, kPolarOutline,
                             {{0, colors[k]}, {1, colors[k] * 0.45}}));
    r.ops.push_back(gradient(k, LayerKind::Intensity, GradientKind::Linear, kPolarCentre,
                             kPolarOutline, {grey(0, 1.0), grey(0.65, 0.8), grey(1, 0.0)}));
  }
  return r;
}

ExampleRecipe fig8Dispersion() {
  ExampleRecipe r{"fig8-dispersion",
                  baseDocument("Figure 8: dispersion",
                               "Dispersion-like effect: a circle with a white gradient at normal "
                               "incidence, a rectangle with a rainbow gradient at grazing keys "
                               "(Cartesian lookup).",
                               64),
                  {}};
  r.base.scene.mesh = "vase";
  addCanonicalConfigs(r.base, Parameterisation::Cartesian);
  r.ops.push_back(SketchFitOp{0, circleStroke(0.2), std::nullopt, true});
  r.ops.push_back(gradient(0, LayerKind::Color, GradientKind::Radial, {0.5, 0.5}, {1.0, 0.5},
                           {{0, kWhite}, {1, Rgb(0.35)}}));
  r.ops.push_back(gradient(0, LayerKind::Intensity, GradientKind::Radial, {0.5, 0.5}, {1.0, 0.5},
                           {grey(0, 1.0), grey(1, 0.0)}));
  const std::vector<GradientStop> rainbow = {{0.0, {0.45, 0.0, 0.8}}, {0.2, {0.0, 0.1, 1.0}},
                                             {0.4, {0.0, 0.9, 0.2}},  {0.6, {1.0, 0.95, 0.0}},
                                             {0.8, {1.0, 0.35, 0.0}}, {1.0, {0.9, 0.0, 0.0}}};
  for (int k = 1; k < 3; ++k) {
    r.ops.push_back(SketchFitOp{k, rectangleStroke(0.42, 0.2), std::nullopt, true});
    r.ops.push_back(
        gradient(k, LayerKind::Color, GradientKind::Linear, {0.05, 0.5}, {0.95, 0.5}, rainbow));
    r.ops.push_back(gradient(k, LayerKind::Intensity, GradientKind::Radial, {0.5, 0.5}, {1.2, 0.5},
                             {grey(0, 1.0), grey(0.8, 0.9), grey(1, 0.3)}));
  }
  return r;
}

ExampleRecipe fig9Smiley() {
  ExampleRecipe r{"fig9-smiley",
                  baseDocument("Figure 9: smiley",
                               "Bitmap deformation: a smiley drawn into the intensity layer, "
                               "enclosed and deformed by the curve (Cartesian lookup).",
                               40),
                  {}};
  r.base.scene.mesh = "vase";
  Configuration c =
      makeConfiguration("normal", kNormalKey, 40, 0.3, kDefaultLayerSize, {1.0, 0.92, 0.7}, 0.0);
  c.parameterisation = Parameterisation::Cartesian;
  r.base.highlight.configs.push_back(std::move(c));
  r.ops.push_back(SketchFitOp{0, circleStroke(0.32), std::nullopt, true});
  // The smiley, in layer space (Cartesian: (0.5, 0.5) is the highlight's centre).
  const Vec2 centre{0.5, 0.5};
  r.ops.push_back(brush(0, LayerKind::Intensity, arcPoints(centre, 0.4, 0, 360, 97), 0.04, 1.0));
  r.ops.push_back(brush(0, LayerKind::Intensity, {{0.37, 0.63}}, 0.06, 1.0));
  r.ops.push_back(brush(0, LayerKind::Intensity, {{0.63, 0.63}}, 0.06, 1.0));
  r.ops.push_back(brush(0, LayerKind::Intensity, arcPoints(centre, 0.22, 200, 340, 41), 0.04, 1.0));
  return r;
}

ExampleRecipe fig10Colours() {
  ExampleRecipe r{"fig10-colours",
                  baseDocument("Figure 10: colours",
                               "Circular shape with complex colour layers per configuration and "
                               "one shared intensity layer.",
                               48),
                  {}};
  addCanonicalConfigs(r.base, Parameterisation::Cartesian);
  for (int k = 0; k < 3; ++k)
    r.ops.push_back(SketchFitOp{k, circleStroke(0.3), std::nullopt, true});
  // Normal incidence: an angular rainbow about the centre.
  r.ops.push_back(gradient(
      0, LayerKind::Color, GradientKind::Angular, {0.5, 0.5}, {1, 0.5},
      {{0, {1, 0.1, 0.1}}, {0.33, {0.1, 1, 0.1}}, {0.66, {0.1, 0.2, 1}}, {1, {1, 0.1, 0.1}}}));
  // Tangent: diagonal magenta and cyan stripes.
  std::vector<GradientStop> stripes;
  for (int i = 0; i <= 8; ++i)
    stripes.push_back({i / 8.0, i % 2 ? Rgb(0.1, 0.9, 0.9) : Rgb(0.9, 0.1, 0.8)});
  r.ops.push_back(
      gradient(1, LayerKind::Color, GradientKind::Linear, {0.1, 0.1}, {0.9, 0.9}, stripes));
  // Bitangent: orange to purple, with a painted white streak.
  r.ops.push_back(gradient(2, LayerKind::Color, GradientKind::Radial, {0.5, 0.5}, {1.0, 0.5},
                           {{0, {1, 0.55, 0.05}}, {1, {0.4, 0.05, 0.6}}}));
  BrushStrokeOp streak =
      brush(2, LayerKind::Color, {{0.25, 0.7}, {0.5, 0.6}, {0.75, 0.7}}, 0.05, 1);
  streak.color = kWhite;
  streak.opacity = 0.8;
  r.ops.push_back(streak);
  // The shared intensity layer: concentric rings, the same in every configuration.
  for (int k = 0; k < 3; ++k)
    r.ops.push_back(gradient(k, LayerKind::Intensity, GradientKind::Radial, {0.5, 0.5}, {1.0, 0.5},
                             {grey(0, 1.0), grey(0.3, 1.0), grey(0.4, 0.25), grey(0.55, 1.0),
                              grey(0.8, 0.9), grey(1.0, 0.0)}));
  return r;
}

ExampleRecipe defaultExample() {
  ExampleRecipe r{
      "default",
      baseDocument("default", "A plain round highlight that looks like a Blinn-Phong lobe.", 24),
      {}};
  r.base.highlight.configs.push_back(
      makeConfiguration("normal", kNormalKey, 24, 0.35, kDefaultLayerSize, kWhite, 1.0));
  // Intensity across the polar layer's radius: (1 - s^2)^3, close to a Phong lobe cos^n of the
  // angle off R (r is the sine of that angle), falling smoothly to 0 at the outline. Eleven
  // stops of a vectorial gradient follow it to within 0.02.
  std::vector<GradientStop> lobe;
  for (int i = 0; i <= 10; ++i) {
    const double s = i / 10.0;
    lobe.push_back(grey(s, std::round(std::pow(1.0 - s * s, 3.0) * 1e4) / 1e4));
  }
  r.ops.push_back(
      gradient(0, LayerKind::Intensity, GradientKind::Linear, kPolarCentre, kPolarOutline, lobe));
  return r;
}

}  // namespace

Document makeDefaultDocument() {
  Result<Document> doc = buildRecipe(defaultExample());
  // The recipe is fixed and tested; it cannot fail.
  return doc.ok() ? doc.value() : Document{};
}

std::vector<std::string> exampleIds() {
  return {"default", "fig7-trefoil", "fig8-dispersion", "fig9-smiley", "fig10-colours"};
}

std::optional<ExampleRecipe> exampleRecipe(std::string_view id) {
  if (id == "default") return defaultExample();
  if (id == "fig7-trefoil") return fig7Trefoil();
  if (id == "fig8-dispersion") return fig8Dispersion();
  if (id == "fig9-smiley") return fig9Smiley();
  if (id == "fig10-colours") return fig10Colours();
  return std::nullopt;
}

Result<Document> buildRecipe(const ExampleRecipe& recipe) {
  Document doc = recipe.base;
  for (std::size_t i = 0; i < recipe.ops.size(); ++i) {
    Result<AppliedOp> applied = applyOp(doc, recipe.ops[i]);
    if (!applied) return prefixed(applied.problems(), "/ops/" + std::to_string(i));
  }
  doc.version = 0;
  return doc;
}

}  // namespace glint
