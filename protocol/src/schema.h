// The wire schema, version 1 (private to protocol/; docs/protocol.md is its prose form): the
// field names, which fields are required, the enum names and the type-level limits of every
// struct that travels as JSON. Each describe() lists a struct's fields once and serves both
// directions (see json_reader.h); the few values whose form is not one field per member (layers
// and float blobs) have their own read() and encode().
//
// Field names are the C++ member names, except where a member is called "kind" (GradientOp,
// FilterOp): on the wire "kind" names the op, so those travel as "gradient" and "filter".
//
// Rule of thumb for required vs optional: a field without which the value would be guessed
// (a target index, the payload of an op, a curve's radius) is required; a field with a natural
// default (a tool setting, a camera angle, a tangent of 0) is optional and takes the default of
// the C++ struct. Optional fields are nevertheless always written, except empty std::optionals
// and io.optionalUnless fields that hold the value it names (a field added later, so that values
// that do not use it encode byte for byte as before: a camera's target).
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "glint/core/blend.h"
#include "glint/core/document.h"
#include "glint/core/fit.h"
#include "glint/core/layer.h"
#include "glint/core/layer_description.h"
#include "glint/core/ops.h"
#include "glint/core/polar_curve.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/messages.h"
#include "json_reader.h"
#include "json_writer.h"

namespace glint::protocol::detail {

// ---- enum names -----------------------------------------------------------------------------

template <>
struct EnumNames<Parameterisation> {
  static constexpr std::array kValues{
      std::pair{Parameterisation::Polar, std::string_view("polar")},
      std::pair{Parameterisation::Cartesian, std::string_view("cartesian")}};
};

template <>
struct EnumNames<LayerKind> {
  static constexpr std::array kValues{
      std::pair{LayerKind::Color, std::string_view("color")},
      std::pair{LayerKind::Intensity, std::string_view("intensity")}};
};

template <>
struct EnumNames<PaintSpace> {
  static constexpr std::array kValues{std::pair{PaintSpace::Layer, std::string_view("layer")},
                                      std::pair{PaintSpace::Plane, std::string_view("plane")}};
};

template <>
struct EnumNames<GradientKind> {
  static constexpr std::array kValues{
      std::pair{GradientKind::Linear, std::string_view("linear")},
      std::pair{GradientKind::Radial, std::string_view("radial")},
      std::pair{GradientKind::Angular, std::string_view("angular")}};
};

template <>
struct EnumNames<FilterKind> {
  static constexpr std::array kValues{std::pair{FilterKind::Gain, std::string_view("gain")},
                                      std::pair{FilterKind::Gamma, std::string_view("gamma")},
                                      std::pair{FilterKind::Blur, std::string_view("blur")}};
};

/// How float data travels. One encoding today; the field exists so that another (8-bit, PNG)
/// can be added without changing the meaning of old messages.
enum class BlobEncoding { F32LeBase64 };

template <>
struct EnumNames<BlobEncoding> {
  static constexpr std::array kValues{
      std::pair{BlobEncoding::F32LeBase64, std::string_view("f32le-base64")}};
};

// ---- limits ---------------------------------------------------------------------------------
// Type-level limits follow from core's constants alone; whether an index exists in a particular
// document is for validateOp.

inline constexpr IntRange kConfigIndex{0, kMaxConfigurations - 1};
/// add-configuration's position: -1 appends.
inline constexpr IntRange kInsertIndex{-1, kMaxConfigurations - 1};
inline constexpr IntRange kPointIndex{0, kMaxControlPoints - 1};
inline constexpr IntRange kPointCount{kMinControlPoints, kMaxControlPoints};
inline constexpr IntRange kLayerSide{kMinLayerSize, kMaxLayerSize};
inline constexpr IntRange kImageSide{1, kMaxImageSide};
inline constexpr int kMaxTilesPerSide = (kMaxLayerSize + kTileSize - 1) / kTileSize;
inline constexpr IntRange kTileIndex{0, kMaxTilesPerSide - 1};
/// Document versions stay below 2^53 so that JavaScript reads them exactly.
inline constexpr IntRange kDocumentVersion{0, (1LL << 53) - 1};

inline constexpr MaxItems kMaxAngles{kMaxControlPoints};
inline constexpr MaxItems kMaxConfigs{kMaxConfigurations};
inline constexpr MaxItems kMaxLightCount{kMaxLights};
inline constexpr MaxItems kMaxStroke{kMaxStrokePoints};
inline constexpr MaxItems kMaxStops{kMaxGradientStops};
inline constexpr MaxItems kMaxTiles{kMaxTilesPerSide * kMaxTilesPerSide};

// ---- float data ("encoding" + "data") -------------------------------------------------------

/// What a blob of float32 values must hold.
struct FloatShape {
  /// Exactly `texels` texels (the size is known).
  static FloatShape exactly(std::size_t channels, std::size_t texels) {
    return {channels, texels, texels};
  }
  /// Between 1 and `maxTexels` texels.
  static FloatShape upTo(std::size_t channels, std::size_t maxTexels) {
    return {channels, std::nullopt, maxTexels};
  }

  std::size_t channels = 1;           ///< values per texel (3 colour, 1 intensity)
  std::optional<std::size_t> texels;  ///< exact texel count, when the size is known
  std::size_t maxTexels = 0;          ///< otherwise: between 1 and maxTexels texels
};

/// "data": base64 of little-endian float32, all finite, shaped as `shape` says.
bool read(const Value& v, std::vector<float>& out, const FloatShape& shape);
nlohmann::json encode(const std::vector<float>& values, const FloatShape& shape);

/// The "encoding" and "data" fields of a blob. Data in an encoding this version does not know
/// is not judged: its problems would only restate the encoding's.
template <typename Io, typename Values>
void describeFloatData(Io& io, Values& values, const FloatShape& shape) {
  BlobEncoding encoding = BlobEncoding::F32LeBase64;
  if (io.required("encoding", encoding)) {
    io.required("data", values, shape);
  } else {
    io.skip("data");
  }
}

// ---- layers ---------------------------------------------------------------------------------

/// Where a layer sits decides what it must say about its size.
struct LayerShape {
  /// The side every layer has without saying so (a document's highlight.layerSize); nullopt for
  /// a layer that stands alone (a configuration inside an op) and states width and height.
  std::optional<int> impliedSide;
  /// False when the document's layerSize itself could not be read: sizes are then not compared
  /// with it (that would only repeat the layerSize problem).
  bool compareSide = true;
};

/// {"fill": texel} (uniform) or {"width", "height", "encoding", "data"}, either with an optional
/// "description": the layer's vector description (layer_description.h). The texels stay on the
/// wire (the studio's mirror and scripts read them and never rasterise) and are authoritative: a
/// decoded description is kept only when rasterising it gives exactly those texels.
bool read(const Value& v, ColorLayer& out, const LayerShape& shape);
bool read(const Value& v, IntensityLayer& out, const LayerShape& shape);
nlohmann::json encode(const ColorLayer& layer, const LayerShape& shape);
nlohmann::json encode(const IntensityLayer& layer, const LayerShape& shape);

// ---- documents ------------------------------------------------------------------------------

template <typename Io>
void describe(Io& io, Like<ControlPoint> auto& p) {
  io.required("radius", p.radius);
  io.optional("tangentLeft", p.tangentLeft);
  io.optional("tangentRight", p.tangentRight);
}

template <typename Io>
void describe(Io& io, Like<Configuration> auto& c, const LayerShape& layers) {
  io.required("name", c.name);
  io.required("key", c.key);
  io.required("points", c.points, kMaxAngles);
  io.optional("parameterisation", c.parameterisation);
  io.required("color", c.color, layers);
  io.required("intensity", c.intensity, layers);
}

template <typename Io>
void describe(Io& io, Like<Highlight> auto& h) {
  io.required("angles", h.angles, kMaxAngles);
  const bool sideOk = io.optional("layerSize", h.layerSize, kLayerSide);
  io.required("configs", h.configs, kMaxConfigs, LayerShape{h.layerSize, sideOk});
  io.optional("selected", h.selected, kConfigIndex);
}

template <typename Io>
void describe(Io& io, Like<DirectionalLight> auto& l) {
  io.required("direction", l.direction);
  io.optional("color", l.color);
}

template <typename Io>
void describe(Io& io, Like<Camera> auto& c) {
  io.optional("yaw", c.yaw);
  io.optional("pitch", c.pitch);
  io.optional("distance", c.distance);
  io.optional("fovY", c.fovY);
  // Written only when panned: documents, examples and messages without a pan stay as they were.
  io.optionalUnless("target", c.target, Vec3(0, 0, 0));
}

template <typename Io>
void describe(Io& io, Like<Scene> auto& s) {
  io.optional("diffuse", s.diffuse);
  io.optional("lights", s.lights, kMaxLightCount);
  io.optional("mesh", s.mesh);
  io.optional("camera", s.camera);
  io.optional("background", s.background);
  io.optional("tangentRotation", s.tangentRotation);
}

/// The document's fields except "v", which decodeDocument checks before anything else.
template <typename Io>
void describe(Io& io, Like<Document> auto& d) {
  io.optional("name", d.name);
  io.optional("description", d.description);
  io.optional("scene", d.scene);
  io.required("highlight", d.highlight);
  io.optional("version", d.version, kDocumentVersion);
}

template <typename Io>
void describe(Io& io, Like<PolarCurve> auto& c) {
  io.required("angles", c.angles, kMaxAngles);
  io.required("points", c.points, kMaxAngles);
}

/// A fit's report (the answer of /api/fit, a fit's ack), in the wire's snake_case names.
inline constexpr IntRange kReportCount{0, std::numeric_limits<int>::max()};
/// The report's lists: a bound a fit never reaches (it lists the first 64 dropped points and a
/// few notes), so that a decoder never allocates without limit.
inline constexpr MaxItems kMaxReportItems{1u << 16};

template <typename Io>
void describe(Io& io, Like<FitReport> auto& r) {
  io.required("rms", r.rms);
  io.required("max", r.max);
  io.required("star_shaped", r.starShaped);
  io.required("coverage", r.coverage);
  io.required("overlap", r.overlap);
  io.required("iterations", r.iterations, kReportCount);
  io.required("solve_ms", r.solveMs);
  io.required("samples", r.samples, kReportCount);
  io.required("input_points", r.inputPoints, kReportCount);
  io.required("converged", r.converged);
  // Newer than the rest: a report written before stray points were looked for has none of them.
  io.optional("dropped", r.dropped, kReportCount);
  io.optional("dropped_points", r.droppedPoints, kMaxReportItems, kReportCount);
  io.optional("jitter", r.jitter);
  io.required("notes", r.notes, kMaxReportItems);
}

// ---- op parts -------------------------------------------------------------------------------

template <typename Io>
void describe(Io& io, Like<AngleArc> auto& a) {
  io.required("begin", a.begin);
  io.required("end", a.end);
}

template <typename Io>
void describe(Io& io, Like<GradientStop> auto& s) {
  io.required("position", s.position);
  io.required("color", s.color);
}

/// A gradient of a layer's vector description (gradient.h): a gradient op's parameters, under
/// the op's own names ("gradient" is its kind).
template <typename Io>
void describe(Io& io, Like<Gradient> auto& g) {
  io.required("gradient", g.kind);
  io.required("start", g.start);
  io.required("end", g.end);
  io.required("stops", g.stops, MaxItems{kMaxDescribedStops});
  io.optional("opacity", g.opacity);
}

/// A layer's vector description (layer_description.h): the fill and the gradients over it.
template <typename Io>
void describe(Io& io, Like<ColorDescription> auto& d) {
  io.required("fill", d.fill);
  io.optional("gradients", d.gradients, MaxItems{kMaxDescribedGradients});
}
template <typename Io>
void describe(Io& io, Like<IntensityDescription> auto& d) {
  io.required("fill", d.fill);
  io.optional("gradients", d.gradients, MaxItems{kMaxDescribedGradients});
}

/// Values per texel of a layer kind.
constexpr std::size_t channelsOf(LayerKind layer) {
  return layer == LayerKind::Color ? 3 : 1;
}

/// A tile's texel count is known only up to its channels (edge tiles of a layer whose size is
/// not a multiple of kTileSize are smaller); `layerKnown` is false when the op's "layer" was bad.
struct TileShape {
  LayerKind layer = LayerKind::Color;
  bool layerKnown = true;
};

template <typename Io>
void describe(Io& io, Like<LayerTile> auto& t, const TileShape& shape) {
  io.required("x", t.x, kTileIndex);
  io.required("y", t.y, kTileIndex);
  constexpr std::size_t kTexels = static_cast<std::size_t>(kTileSize) * kTileSize;
  describeFloatData(io, t.texels,
                    shape.layerKnown ? FloatShape::upTo(channelsOf(shape.layer), kTexels)
                                     : FloatShape::upTo(1, 3 * kTexels));
}

// ---- ops (fields other than "kind") ----------------------------------------------------------

template <typename Io>
void describe(Io& io, Like<SketchFitOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("points", op.points, kMaxStroke);
  io.optional("arc", op.arc);
  io.optional("closed", op.closed);
}

template <typename Io>
void describe(Io& io, Like<EditControlPointOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("index", op.index, kPointIndex);
  io.optional("radius", op.radius);
  io.optional("tangentLeft", op.tangentLeft);
  io.optional("tangentRight", op.tangentRight);
}

template <typename Io>
void describe(Io& io, Like<ScaleCurveOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("factor", op.factor);
}

template <typename Io>
void describe(Io& io, Like<ResampleCurveOp> auto& op) {
  io.required("count", op.count, kPointCount);
}

template <typename Io>
void describe(Io& io, Like<SetCurvesOp> auto& op) {
  io.required("angles", op.angles, kMaxAngles);
  io.required("points", op.points, kMaxConfigs, kMaxAngles);
}

template <typename Io>
void describe(Io& io, Like<BrushStrokeOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("layer", op.layer);
  io.optional("space", op.space);
  io.required("points", op.points, kMaxStroke);
  io.optional("radius", op.radius);
  io.optional("hardness", op.hardness);
  io.optional("opacity", op.opacity);
  io.optional("color", op.color);
  io.optional("value", op.value);
  io.optional("eraser", op.eraser);
}

template <typename Io>
void describe(Io& io, Like<GradientOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("layer", op.layer);
  io.optional("space", op.space);
  // "kind" names the op on the wire, so the gradient's own kind is called "gradient".
  io.required("gradient", op.kind);
  io.required("start", op.start);
  io.required("end", op.end);
  io.required("stops", op.stops, kMaxStops);
  io.optional("opacity", op.opacity);
}

template <typename Io>
void describe(Io& io, Like<FilterOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("filter", op.kind);  // "kind" names the op, as for gradients
  io.required("amount", op.amount);
}

template <typename Io>
void describe(Io& io, Like<SetLayerOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  const bool layerOk = io.required("layer", op.layer);
  const bool widthOk = io.required("width", op.width, kImageSide);
  const bool heightOk = io.required("height", op.height, kImageSide);
  const std::size_t channels = layerOk ? channelsOf(op.layer) : 1;
  describeFloatData(
      io, op.pixels,
      layerOk && widthOk && heightOk
          ? FloatShape::exactly(
                channels, static_cast<std::size_t>(op.width) * static_cast<std::size_t>(op.height))
          : FloatShape::upTo(channels, static_cast<std::size_t>(kMaxImageSide) * kMaxImageSide));
}

template <typename Io>
void describe(Io& io, Like<RestoreTilesOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  const bool layerOk = io.required("layer", op.layer);
  io.required("tiles", op.tiles, kMaxTiles, TileShape{op.layer, layerOk});
  // The restored layer's vector description (ops.h); written only when the op has one.
  io.optional("colorDescription", op.colorDescription);
  io.optional("intensityDescription", op.intensityDescription);
}

template <typename Io>
void describe(Io& io, Like<AddConfigurationOp> auto& op) {
  io.optional("index", op.index, kInsertIndex);
  // key and name are optional because a "source" replaces them (undoing a removal sends one).
  io.optional("key", op.key);
  io.optional("name", op.name);
  io.optional("source", op.source, LayerShape{});
  io.optional("select", op.select, kConfigIndex);
}

template <typename Io>
void describe(Io& io, Like<RemoveConfigurationOp> auto& op) {
  io.required("index", op.index, kConfigIndex);
}

template <typename Io>
void describe(Io& io, Like<SelectConfigurationOp> auto& op) {
  io.required("index", op.index, kConfigIndex);
}

template <typename Io>
void describe(Io& io, Like<SetKeyDirectionOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("key", op.key);
}

template <typename Io>
void describe(Io& io, Like<SetParameterisationOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("parameterisation", op.parameterisation);
}

template <typename Io>
void describe(Io& io, Like<RenameConfigurationOp> auto& op) {
  io.required("config", op.config, kConfigIndex);
  io.required("name", op.name);
}

template <typename Io>
void describe(Io& io, Like<SetDiffuseOp> auto& op) {
  io.required("color", op.color);
}

template <typename Io>
void describe(Io& io, Like<SetLightsOp> auto& op) {
  io.required("lights", op.lights, kMaxLightCount);
}

template <typename Io>
void describe(Io& io, Like<SetMeshOp> auto& op) {
  io.required("mesh", op.mesh);
}

template <typename Io>
void describe(Io& io, Like<SetCameraOp> auto& op) {
  io.required("camera", op.camera);
}

template <typename Io>
void describe(Io& io, Like<SetBackgroundOp> auto& op) {
  io.required("color", op.color);
}

template <typename Io>
void describe(Io& io, Like<SetTangentRotationOp> auto& op) {
  io.required("degrees", op.degrees);
}

/// A document's fields but its name and version, as a document holds them (the layers at the
/// highlight's layerSize).
template <typename Io>
void describe(Io& io, Like<SetDocumentOp> auto& op) {
  io.optional("description", op.description);
  io.required("scene", op.scene);
  io.required("highlight", op.highlight);
}

template <typename Io>
void describe(Io& io, Like<SurfacePoint> auto& p) {
  io.required("position", p.position);
  io.required("normal", p.normal);
}

/// A comment's pin (messages.h): the same fields in a `comment` message, a REST body, a stored
/// row and a broadcast comment.
template <typename Io>
void describe(Io& io, Like<CommentPin> auto& pin) {
  io.required("light", pin.light);
  io.required("camera", pin.camera);
  io.optional("point", pin.point);
  io.optional("plane", pin.plane);
}

}  // namespace glint::protocol::detail
