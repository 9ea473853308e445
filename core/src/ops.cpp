#include "glint/core/ops.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "checks.h"
#include "glint/core/layer_description.h"
#include "paint.h"

namespace glint {

namespace {

using checks::Checker;

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

void checkPoints(const Checker& c, const std::vector<Vec2>& points, std::size_t limit) {
  if (points.empty() || points.size() > limit) {
    c.fail("must hold between 1 and " + std::to_string(limit) + " points");
    return;
  }
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!isFinite(points[i])) {
      c.at(i).fail("must be finite numbers");
      return;
    }
}

SetCurvesOp snapshotCurves(const Highlight& h) {
  SetCurvesOp s;
  s.angles = h.angles;
  for (const Configuration& c : h.configs) s.points.push_back(c.points);
  return s;
}

Configuration& configOf(Document& doc, int index) {
  return doc.highlight.configs[index];
}

// ---- validation, one function per op kind --------------------------------------------------

struct Validator {
  const Document& doc;
  Checker c;

  void operator()(const SketchFitOp& op) const {
    if (!c.at("config").configIndex(doc, op.config)) return;
    if (op.points.size() < 3 || op.points.size() > kMaxStrokePoints) {
      c.at("points").fail("must hold between 3 and " + std::to_string(kMaxStrokePoints) +
                          " points");
      return;
    }
    checkPoints(c.at("points"), op.points, kMaxStrokePoints);
    if (op.arc) {
      c.at("arc").at("begin").number(op.arc->begin, -1e3, 1e3);
      c.at("arc").at("end").number(op.arc->end, -1e3, 1e3);
    }
  }
  void operator()(const EditControlPointOp& op) const {
    if (!c.at("config").configIndex(doc, op.config)) return;
    c.at("index").integer(op.index, 0, static_cast<long long>(doc.highlight.angles.size()) - 1);
    if (op.radius) c.at("radius").number(*op.radius, kMinCurveRadius, kMaxCurveRadius);
    if (op.tangentLeft)
      c.at("tangentLeft").number(*op.tangentLeft, -kMaxCurveTangent, kMaxCurveTangent);
    if (op.tangentRight)
      c.at("tangentRight").number(*op.tangentRight, -kMaxCurveTangent, kMaxCurveTangent);
    if (!op.radius && !op.tangentLeft && !op.tangentRight)
      c.fail("must set at least one of radius, tangentLeft, tangentRight");
  }
  void operator()(const ScaleCurveOp& op) const {
    c.at("config").configIndex(doc, op.config);
    c.at("factor").numberAbove(op.factor, 0, 100);
  }
  void operator()(const ResampleCurveOp& op) const {
    c.at("count").integer(op.count, kMinControlPoints, kMaxControlPoints);
  }
  void operator()(const SetCurvesOp& op) const {
    checks::checkAngles(c.at("angles"), op.angles);
    if (op.points.size() != doc.highlight.configs.size()) {
      c.at("points").fail("must hold one list per configuration (" +
                          std::to_string(doc.highlight.configs.size()) + ")");
      return;
    }
    for (std::size_t k = 0; k < op.points.size(); ++k) {
      if (op.points[k].size() != op.angles.size()) {
        c.at("points").at(k).fail("must hold one control point per angle (" +
                                  std::to_string(op.angles.size()) + ")");
        continue;
      }
      for (std::size_t i = 0; i < op.points[k].size(); ++i)
        checks::checkControlPoint(c.at("points").at(k).at(i), op.points[k][i]);
    }
  }
  void operator()(const BrushStrokeOp& op) const {
    c.at("config").configIndex(doc, op.config);
    checkPoints(c.at("points"), op.points, kMaxBrushPoints);
    c.at("radius").numberAbove(op.radius, 0, 1);
    c.at("hardness").number(op.hardness, 0, 1);
    c.at("opacity").number(op.opacity, 0, 1);
    c.at("color").color(op.color);
    c.at("value").number(op.value, 0, checks::kMaxTexelValue);
  }
  void operator()(const GradientOp& op) const {
    c.at("config").configIndex(doc, op.config);
    checks::checkGradient(c, op.start, op.end, op.stops, kMaxGradientStops, op.opacity);
  }
  void operator()(const FilterOp& op) const {
    c.at("config").configIndex(doc, op.config);
    switch (op.kind) {
      case FilterKind::Gain:
        c.at("amount").number(op.amount, 0, 100);
        break;
      case FilterKind::Gamma:
        c.at("amount").numberAbove(op.amount, 0, 10);
        break;
      case FilterKind::Blur:
        c.at("amount").number(op.amount, 0, 64);
        break;
    }
  }
  void operator()(const SetLayerOp& op) const {
    c.at("config").configIndex(doc, op.config);
    if (!c.at("width").integer(op.width, 1, kMaxImportSide) ||
        !c.at("height").integer(op.height, 1, kMaxImportSide))
      return;
    const std::size_t expected =
        static_cast<std::size_t>(op.width) * op.height * paint::channels(op.layer);
    if (op.pixels.size() != expected) {
      c.at("data").fail("must hold " + std::to_string(expected) + " values (width x height x " +
                        std::to_string(paint::channels(op.layer)) + ")");
      return;
    }
    for (std::size_t i = 0; i < op.pixels.size(); ++i)
      if (!std::isfinite(op.pixels[i]) || op.pixels[i] < 0 || op.pixels[i] > 1e4) {
        c.at("data").fail("value " + std::to_string(i) + " must be finite, >= 0 and <= 10000");
        return;
      }
  }
  void operator()(const RestoreTilesOp& op) const {
    if (!c.at("config").configIndex(doc, op.config)) return;
    c.at("tiles").absorb(paint::validateTiles(doc.highlight.layerSize, op.layer, op.tiles));
    if (op.colorDescription) {
      if (op.layer != LayerKind::Color)
        c.at("colorDescription").fail("is only allowed with layer \"color\"");
      else
        c.at("colorDescription").absorb(validateDescription(*op.colorDescription));
    }
    if (op.intensityDescription) {
      if (op.layer != LayerKind::Intensity)
        c.at("intensityDescription").fail("is only allowed with layer \"intensity\"");
      else
        c.at("intensityDescription").absorb(validateDescription(*op.intensityDescription));
    }
  }
  void operator()(const AddConfigurationOp& op) const {
    const Highlight& h = doc.highlight;
    if (h.configs.size() >= static_cast<std::size_t>(kMaxConfigurations)) {
      c.fail("a highlight holds at most " + std::to_string(kMaxConfigurations) + " configurations");
      return;
    }
    if (op.index != -1)
      c.at("index").integer(op.index, 0, static_cast<long long>(h.configs.size()));
    if (op.select) c.at("select").integer(*op.select, 0, static_cast<long long>(h.configs.size()));
    const Vec3 key = op.source ? op.source->key : op.key;
    const Checker keyAt = op.source ? c.at("source").at("key") : c.at("key");
    checks::checkKey(keyAt, key);
    checks::checkKeyDistinct(keyAt, h, key, -1);
    if (op.source) {
      const Configuration& s = *op.source;
      const Checker sc = c.at("source");
      sc.at("name").name(s.name);
      if (s.points.size() != h.angles.size()) {
        sc.at("points").fail("must hold one control point per angle (" +
                             std::to_string(h.angles.size()) + ")");
      } else {
        for (std::size_t i = 0; i < s.points.size(); ++i)
          checks::checkControlPoint(sc.at("points").at(i), s.points[i]);
      }
      const int size = h.layerSize;
      if (s.color.width() != size || s.color.height() != size)
        sc.at("color").fail("must be " + std::to_string(size) + " x " + std::to_string(size));
      if (s.intensity.width() != size || s.intensity.height() != size)
        sc.at("intensity").fail("must be " + std::to_string(size) + " x " + std::to_string(size));
    } else {
      c.at("name").name(op.name);
    }
  }
  void operator()(const RemoveConfigurationOp& op) const {
    if (!c.at("index").configIndex(doc, op.index)) return;
    if (doc.highlight.configs.size() == 1) c.fail("cannot remove the only configuration");
  }
  void operator()(const SelectConfigurationOp& op) const {
    c.at("index").configIndex(doc, op.index);
  }
  void operator()(const SetKeyDirectionOp& op) const {
    if (!c.at("config").configIndex(doc, op.config)) return;
    checks::checkKey(c.at("key"), op.key);
    checks::checkKeyDistinct(c.at("key"), doc.highlight, op.key, op.config);
  }
  void operator()(const SetParameterisationOp& op) const {
    c.at("config").configIndex(doc, op.config);
  }
  void operator()(const RenameConfigurationOp& op) const {
    c.at("config").configIndex(doc, op.config);
    c.at("name").name(op.name);
  }
  void operator()(const SetDiffuseOp& op) const { c.at("color").color(op.color); }
  void operator()(const SetLightsOp& op) const { checks::checkLights(c.at("lights"), op.lights); }
  void operator()(const SetMeshOp& op) const { checks::checkMesh(c.at("mesh"), op.mesh); }
  void operator()(const SetCameraOp& op) const { checks::checkCamera(c.at("camera"), op.camera); }
  void operator()(const SetBackgroundOp& op) const { c.at("color").color(op.color); }
  void operator()(const SetTangentRotationOp& op) const {
    c.at("degrees").number(op.degrees, -360, 360);
  }
  void operator()(const SetDocumentOp& op) const {
    checks::checkContent(c, op.description, op.scene, op.highlight);
  }
};

// ---- application: each returns the exact inverse ---------------------------------------------

/// Drops from a paint op's saved tiles the ones it left exactly as they were (compared after the
/// op ran): the inverse restores the same layer with less, and so the log, the undo lists, the
/// op's effect and its undo footprint hold what changed, not the whole layer.
void keepChangedTiles(const Configuration& c, RestoreTilesOp& saved) {
  std::vector<std::pair<int, int>> which;
  which.reserve(saved.tiles.size());
  for (const LayerTile& t : saved.tiles) which.emplace_back(t.x, t.y);
  const std::vector<LayerTile> now = paint::saveTiles(c, saved.layer, which);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < saved.tiles.size(); ++i) {
    if (saved.tiles[i].texels == now[i].texels) continue;
    if (kept != i) saved.tiles[kept] = std::move(saved.tiles[i]);  // never a self-move
    ++kept;
  }
  saved.tiles.resize(kept);
}

/// Records in an inverse the vector description a layer has before a paint op (none: the
/// restored layer is texels only, as it was).
void saveDescription(const Configuration& c, RestoreTilesOp& into) {
  if (into.layer == LayerKind::Color) {
    if (const ColorDescription* d = c.color.description()) into.colorDescription = *d;
  } else if (const IntensityDescription* d = c.intensity.description()) {
    into.intensityDescription = *d;
  }
}

/// Sets the description a restore-tiles names, once its tiles are written (ops.h), and drops the
/// layer's description when it names none: the layer then is texels only, as it was when the op
/// was saved. Written tiles drop it already; this also holds for an op that writes no tile (the
/// inverse of a paint op that changed no texel, such as a gradient of opacity 0 that still
/// lengthened the layer's description; the fuzzer found it).
void restoreDescription(Configuration& c, const RestoreTilesOp& op) {
  if (op.layer == LayerKind::Color) {
    if (op.colorDescription)
      describeIfExact(c.color, *op.colorDescription);
    else
      c.color.setDescriptionUnchecked(nullptr);  // clearing never breaks the invariant
  }
  if (op.layer == LayerKind::Intensity) {
    if (op.intensityDescription)
      describeIfExact(c.intensity, *op.intensityDescription);
    else
      c.intensity.setDescriptionUnchecked(nullptr);
  }
}

/// A layer-space gradient appended to the description a layer has, or the fill of a uniform
/// one: the layer's description after the op (nullopt: texels only).
template <typename Texel>
std::optional<LayerDescription<Texel>> appended(const Layer<Texel>& layer, const GradientOp& op) {
  if (op.space != PaintSpace::Layer) return std::nullopt;
  std::optional<LayerDescription<Texel>> d = extensibleDescription(layer);
  if (d) d->gradients.push_back(Gradient{op.kind, op.start, op.end, op.stops, op.opacity});
  return d;
}

struct Applier {
  Document& doc;
  const FitOptions& fitOptions;

  Result<AppliedOp> operator()(const SketchFitOp& op) const {
    Highlight& h = doc.highlight;
    SetCurvesOp before = snapshotCurves(h);
    FitOptions options = fitOptions;
    options.closed = op.closed;
    Configuration& c = configOf(doc, op.config);
    auto fitted = fitCurve(op.points, h.angles, c.points, op.arc, options);
    if (!fitted) return fitted.problems();
    c.points = std::move(fitted->curve.points);
    return AppliedOp{std::move(before), fitted->report};
  }
  Result<AppliedOp> operator()(const EditControlPointOp& op) const {
    ControlPoint& p = configOf(doc, op.config).points[op.index];
    EditControlPointOp inverse{op.config, op.index, p.radius, p.tangentLeft, p.tangentRight};
    if (op.radius) p.radius = *op.radius;
    if (op.tangentLeft) p.tangentLeft = *op.tangentLeft;
    if (op.tangentRight) p.tangentRight = *op.tangentRight;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const ScaleCurveOp& op) const {
    SetCurvesOp before = snapshotCurves(doc.highlight);
    for (ControlPoint& p : configOf(doc, op.config).points) {
      p.radius = std::clamp(p.radius * op.factor, kMinCurveRadius, kMaxCurveRadius);
      p.tangentLeft = std::clamp(p.tangentLeft * op.factor, -kMaxCurveTangent, kMaxCurveTangent);
      p.tangentRight = std::clamp(p.tangentRight * op.factor, -kMaxCurveTangent, kMaxCurveTangent);
    }
    return AppliedOp{std::move(before), {}};
  }
  Result<AppliedOp> operator()(const ResampleCurveOp& op) const {
    Highlight& h = doc.highlight;
    SetCurvesOp before = snapshotCurves(h);
    const std::vector<double> angles = uniformAngles(op.count);
    for (Configuration& c : h.configs) c.points = resampleCurve(h.angles, c.points, angles);
    h.angles = angles;
    return AppliedOp{std::move(before), {}};
  }
  Result<AppliedOp> operator()(const SetCurvesOp& op) const {
    Highlight& h = doc.highlight;
    SetCurvesOp before = snapshotCurves(h);
    h.angles = op.angles;
    for (std::size_t k = 0; k < h.configs.size(); ++k) h.configs[k].points = op.points[k];
    return AppliedOp{std::move(before), {}};
  }
  Result<AppliedOp> operator()(const BrushStrokeOp& op) const {
    Configuration& c = configOf(doc, op.config);
    const paint::Coverage coverage = paint::brushCoverage(doc.highlight, c, op);
    RestoreTilesOp inverse{op.config, op.layer, paint::saveTiles(c, op.layer, coverage.tiles)};
    saveDescription(c, inverse);
    paint::applyBrush(c, op, coverage);
    keepChangedTiles(c, inverse);
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const GradientOp& op) const {
    Configuration& c = configOf(doc, op.config);
    RestoreTilesOp inverse{op.config, op.layer, paint::saveAllTiles(c, op.layer)};
    saveDescription(c, inverse);
    // The texels are the old description's; the loop blends the gradient over them exactly as
    // rasterising the longer description does (layer_description.h), so it may be adopted.
    if (op.layer == LayerKind::Color) {
      std::optional<ColorDescription> next = appended(c.color, op);
      paint::applyGradient(doc.highlight, c, op);
      if (next) adoptDescription(c.color, std::move(*next));
    } else {
      std::optional<IntensityDescription> next = appended(c.intensity, op);
      paint::applyGradient(doc.highlight, c, op);
      if (next) adoptDescription(c.intensity, std::move(*next));
    }
    keepChangedTiles(c, inverse);
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const FilterOp& op) const {
    Configuration& c = configOf(doc, op.config);
    RestoreTilesOp inverse{op.config, LayerKind::Intensity,
                           paint::saveAllTiles(c, LayerKind::Intensity)};
    saveDescription(c, inverse);
    paint::applyFilter(c, op);
    keepChangedTiles(c, inverse);
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const SetLayerOp& op) const {
    Configuration& c = configOf(doc, op.config);
    RestoreTilesOp inverse{op.config, op.layer, paint::saveAllTiles(c, op.layer)};
    saveDescription(c, inverse);
    paint::applySetLayer(c, doc.highlight.layerSize, op);
    keepChangedTiles(c, inverse);
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const RestoreTilesOp& op) const {
    Configuration& c = configOf(doc, op.config);
    std::vector<std::pair<int, int>> which;
    for (const LayerTile& t : op.tiles) which.emplace_back(t.x, t.y);
    RestoreTilesOp inverse{op.config, op.layer, paint::saveTiles(c, op.layer, which)};
    saveDescription(c, inverse);
    paint::restoreTiles(c, op.layer, op.tiles);
    restoreDescription(c, op);
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const AddConfigurationOp& op) const {
    Highlight& h = doc.highlight;
    const int index = op.index == -1 ? static_cast<int>(h.configs.size()) : op.index;
    Configuration added;
    if (op.source) {
      added = *op.source;
    } else {
      // Replicate the selected configuration (paper section 2: undefined configurations
      // replicate the default one), under the new key.
      added = h.configs[h.selected];
      added.key = op.key;
      added.name = op.name;
    }
    added.key = checks::storedKey(added.key);
    h.configs.insert(h.configs.begin() + index, std::move(added));
    if (op.select)
      h.selected = *op.select;
    else if (index <= h.selected)
      ++h.selected;
    return AppliedOp{RemoveConfigurationOp{index}, {}};
  }
  Result<AppliedOp> operator()(const RemoveConfigurationOp& op) const {
    Highlight& h = doc.highlight;
    AddConfigurationOp inverse;
    inverse.index = op.index;
    inverse.source = h.configs[op.index];
    inverse.select = h.selected;
    h.configs.erase(h.configs.begin() + op.index);
    if (h.selected > op.index || h.selected >= static_cast<int>(h.configs.size()))
      h.selected = std::max(h.selected - 1, 0);
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const SelectConfigurationOp& op) const {
    SelectConfigurationOp inverse{doc.highlight.selected};
    doc.highlight.selected = op.index;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const SetKeyDirectionOp& op) const {
    Configuration& c = configOf(doc, op.config);
    SetKeyDirectionOp inverse{op.config, c.key};
    c.key = checks::storedKey(op.key);
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const SetParameterisationOp& op) const {
    Configuration& c = configOf(doc, op.config);
    SetParameterisationOp inverse{op.config, c.parameterisation};
    c.parameterisation = op.parameterisation;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const RenameConfigurationOp& op) const {
    Configuration& c = configOf(doc, op.config);
    RenameConfigurationOp inverse{op.config, c.name};
    c.name = op.name;
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const SetDiffuseOp& op) const {
    SetDiffuseOp inverse{doc.scene.diffuse};
    doc.scene.diffuse = op.color;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const SetLightsOp& op) const {
    SetLightsOp inverse{doc.scene.lights};
    doc.scene.lights = op.lights;
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const SetMeshOp& op) const {
    SetMeshOp inverse{doc.scene.mesh};
    doc.scene.mesh = op.mesh;
    return AppliedOp{std::move(inverse), {}};
  }
  Result<AppliedOp> operator()(const SetCameraOp& op) const {
    SetCameraOp inverse{doc.scene.camera};
    doc.scene.camera = op.camera;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const SetBackgroundOp& op) const {
    SetBackgroundOp inverse{doc.scene.background};
    doc.scene.background = op.color;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const SetTangentRotationOp& op) const {
    SetTangentRotationOp inverse{doc.scene.tangentRotation};
    doc.scene.tangentRotation = op.degrees;
    return AppliedOp{inverse, {}};
  }
  Result<AppliedOp> operator()(const SetDocumentOp& op) const {
    SetDocumentOp inverse{std::move(doc.description), std::move(doc.scene),
                          std::move(doc.highlight)};
    doc.description = op.description;
    doc.scene = op.scene;
    doc.highlight = op.highlight;
    return AppliedOp{std::move(inverse), {}};
  }
};

}  // namespace

const char* opKindName(const Op& op) {
  return std::visit(Overloaded{
                        [](const SketchFitOp&) { return "sketch-fit"; },
                        [](const EditControlPointOp&) { return "edit-control-point"; },
                        [](const ScaleCurveOp&) { return "scale-curve"; },
                        [](const ResampleCurveOp&) { return "resample-curve"; },
                        [](const SetCurvesOp&) { return "set-curves"; },
                        [](const BrushStrokeOp&) { return "brush-stroke"; },
                        [](const GradientOp&) { return "gradient"; },
                        [](const FilterOp&) { return "filter"; },
                        [](const SetLayerOp&) { return "set-layer"; },
                        [](const RestoreTilesOp&) { return "restore-tiles"; },
                        [](const AddConfigurationOp&) { return "add-configuration"; },
                        [](const RemoveConfigurationOp&) { return "remove-configuration"; },
                        [](const SelectConfigurationOp&) { return "select-configuration"; },
                        [](const SetKeyDirectionOp&) { return "set-key-direction"; },
                        [](const SetParameterisationOp&) { return "set-parameterisation"; },
                        [](const RenameConfigurationOp&) { return "rename-configuration"; },
                        [](const SetDiffuseOp&) { return "set-diffuse"; },
                        [](const SetLightsOp&) { return "set-lights"; },
                        [](const SetMeshOp&) { return "set-mesh"; },
                        [](const SetCameraOp&) { return "set-camera"; },
                        [](const SetBackgroundOp&) { return "set-background"; },
                        [](const SetTangentRotationOp&) { return "set-tangent-rotation"; },
                        [](const SetDocumentOp&) { return "set-document"; },
                    },
                    op);
}

std::vector<Problem> validateOp(const Document& doc, const Op& op) {
  std::vector<Problem> problems;
  std::visit(Validator{doc, Checker(problems)}, op);
  return problems;
}

Result<AppliedOp> applyOp(Document& doc, const Op& op, const FitOptions& fitOptions) {
  std::vector<Problem> problems = validateOp(doc, op);
  if (!problems.empty()) return problems;
  Result<AppliedOp> applied = std::visit(Applier{doc, fitOptions}, op);
  if (applied) ++doc.version;
  return applied;
}

}  // namespace glint

namespace glint {

Op effectOf(const Document& after, const Op& op, const Op& inverse) {
  // A set-layer at the layer's own size sets every texel to its pixels exactly (no resampling):
  // the op is its own effect, and its log row keeps one blob for both (docs/storage.md) instead
  // of the same texels again cut into tiles. A 1 x 1 one (clear, fill) sets every texel to its
  // one pixel, exactly: its own effect too, a few bytes instead of every tile of the layer.
  if (const auto* set = std::get_if<SetLayerOp>(&op);
      set &&
      ((set->width == after.highlight.layerSize && set->height == after.highlight.layerSize) ||
       (set->width == 1 && set->height == 1)))
    return op;
  if (const auto* tiles = std::get_if<RestoreTilesOp>(&inverse)) {
    std::vector<std::pair<int, int>> which;
    which.reserve(tiles->tiles.size());
    for (const LayerTile& t : tiles->tiles) which.emplace_back(t.x, t.y);
    const Configuration& c = after.highlight.configs[tiles->config];
    RestoreTilesOp effect{tiles->config, tiles->layer, paint::saveTiles(c, tiles->layer, which)};
    // The description the layer has after the op, so that applying the effect keeps it.
    saveDescription(c, effect);
    return effect;
  }
  if (std::holds_alternative<SetCurvesOp>(inverse)) return snapshotCurves(after.highlight);
  if (const auto* add = std::get_if<AddConfigurationOp>(&op); add && !add->source) {
    const auto* remove = std::get_if<RemoveConfigurationOp>(&inverse);
    AddConfigurationOp effect;
    effect.index = remove->index;
    effect.source = after.highlight.configs[remove->index];
    effect.select = after.highlight.selected;
    return effect;
  }
  return op;
}

}  // namespace glint
