// Shape, paint and scene edits as typed values. Applying an op is deterministic and validated;
// applying returns the op's exact inverse (paint ops keep the overwritten tiles), so undo and
// redo restore documents bit for bit.
//
// Layer-space coordinates (layer.h) are used by paint ops unless `space` is Plane, in which case
// points are sketching-plane coordinates of the configuration's own curve and parameterisation
// (the paper's "precise edition on the final results", Figure 3(a)), mapped to layer space on
// apply.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "glint/core/document.h"
#include "glint/core/fit.h"
#include "glint/core/result.h"

namespace glint {

/// Most points a stroke (sketch or brush) may carry; longer ones are rejected by validation.
inline constexpr std::size_t kMaxStrokePoints = 1'000'000;
/// Most points a brush stroke may carry.
inline constexpr std::size_t kMaxBrushPoints = 100'000;
/// Largest width or height of the pixels of a set-layer op (they are resampled to the layer).
inline constexpr int kMaxImportSide = 8192;
/// Most gradient stops.
inline constexpr std::size_t kMaxGradientStops = 64;
/// Side of the square tiles that paint ops save for their inverse.
inline constexpr int kTileSize = 16;

// ---- shape ----------------------------------------------------------------------------------

/// Sketch-fit: replace the whole curve of a configuration, or only an arc of it, by the fit of a
/// stroke in plane coordinates (fit.h).
struct SketchFitOp {
  int config = 0;
  std::vector<Vec2> points;
  std::optional<AngleArc> arc;  ///< partial re-fit of this arc
  bool closed = true;           ///< whole-curve fit only: join the last point to the first
  bool operator==(const SketchFitOp&) const = default;
};

/// Moves a control point or its tangents. Unset fields keep their value.
struct EditControlPointOp {
  int config = 0;
  int index = 0;
  std::optional<double> radius;
  std::optional<double> tangentLeft;
  std::optional<double> tangentRight;
  bool operator==(const EditControlPointOp&) const = default;
};

/// Scales every radius and tangent of a configuration's curve (smaller = shinier, paper
/// section 3).
struct ScaleCurveOp {
  int config = 0;
  double factor = 1;
  bool operator==(const ScaleCurveOp&) const = default;
};

/// Changes the number of control points of every configuration (uniform angles), resampling each
/// curve (polar_curve.h resampleCurve).
struct ResampleCurveOp {
  int count = 60;
  bool operator==(const ResampleCurveOp&) const = default;
};

/// Sets the shared angles and every configuration's points at once (the inverse of the shape ops;
/// also a plain "replace the curves" edit).
struct SetCurvesOp {
  std::vector<double> angles;
  std::vector<std::vector<ControlPoint>> points;  ///< one list per configuration
  bool operator==(const SetCurvesOp&) const = default;
};

// ---- paint ----------------------------------------------------------------------------------

enum class PaintSpace { Layer, Plane };

/// A brush stroke: round stamps along the polyline. Coverage at a texel is the strongest stamp
/// (a stroke does not build up over itself), with falloff 1 inside `hardness * radius` and a
/// smooth fall to 0 at `radius`; the texel moves towards the target by opacity * coverage.
/// The eraser's target is 0 (black: no highlight) on either layer.
struct BrushStrokeOp {
  int config = 0;
  LayerKind layer = LayerKind::Color;
  PaintSpace space = PaintSpace::Layer;
  std::vector<Vec2> points;
  double radius = 0.05;   ///< in layer-space units (the layer is 1 wide)
  double hardness = 0.5;  ///< 0 soft .. 1 hard
  double opacity = 1;     ///< 0 .. 1
  Rgb color{1, 1, 1};     ///< colour layer target
  double value = 1;       ///< intensity layer target
  bool eraser = false;
  bool operator==(const BrushStrokeOp&) const = default;
};

/// A vectorial gradient rasterised into a layer (GradientKind, GradientStop and the math:
/// gradient.h). Linear: position = projection onto start->end; radial: distance from start over
/// |end - start|; angular: angle about start, measured from the direction start->end, over 2pi.
/// Stops are sorted by position; colours interpolate linearly in linear RGB and clamp beyond the
/// ends. The result blends over the layer with `opacity`. A layer-space gradient on a layer that
/// is uniform or described appends itself to the layer's description (layer_description.h);
/// a plane-space one leaves the layer as texels only.
struct GradientOp {
  int config = 0;
  LayerKind layer = LayerKind::Color;
  PaintSpace space = PaintSpace::Layer;
  GradientKind kind = GradientKind::Linear;
  Vec2 start{0, 0};
  Vec2 end{0, 1};
  std::vector<GradientStop> stops;
  double opacity = 1;
  bool operator==(const GradientOp&) const = default;
};

enum class FilterKind { Gain, Gamma, Blur };

/// A filter on the intensity layer: gain (multiply by amount), gamma (v^amount), blur (Gaussian
/// with sigma = amount texels, separable, wrapped horizontally for polar configurations).
struct FilterOp {
  int config = 0;
  FilterKind kind = FilterKind::Gain;
  double amount = 1;
  bool operator==(const FilterOp&) const = default;
};

/// Sets a layer from decoded pixels (row-major, row 0 first, linear values; colour has 3 channels
/// per pixel, intensity 1). Pixels of another size are resampled to the layer size.
struct SetLayerOp {
  int config = 0;
  LayerKind layer = LayerKind::Color;
  int width = 0;
  int height = 0;
  std::vector<float> pixels;
  bool operator==(const SetLayerOp&) const = default;
};

/// Saved texels of a layer, tile by tile: the inverse of a paint op.
struct LayerTile {
  int x = 0;                  ///< tile column (texel x / kTileSize)
  int y = 0;                  ///< tile row
  std::vector<float> texels;  ///< channels per texel (3 or 1), row-major within the tile
  bool operator==(const LayerTile&) const = default;
};

/// Writes saved tiles back. Writing a tile drops the layer's vector description (layer.h); the
/// description of the layer `layer` names (colorDescription for colour, intensityDescription
/// for intensity; the other must be unset) is then set when given and, the tiles written, the
/// layer's texels are exactly its rasterisation (layer_description.h describeIfExact: else the
/// layer stays texels only, the same texels). Paint ops' inverses carry the description the
/// layer had before them, a gradient's effect the one it has after, so undo and a document
/// loaded from its log keep the description.
struct RestoreTilesOp {
  int config = 0;
  LayerKind layer = LayerKind::Color;
  std::vector<LayerTile> tiles;
  std::optional<LayerDescription<glm::vec3>> colorDescription = std::nullopt;
  std::optional<LayerDescription<float>> intensityDescription = std::nullopt;
  bool operator==(const RestoreTilesOp&) const = default;
};

// ---- configurations -----------------------------------------------------------------------

/// Adds a configuration at `index` (-1: at the end). Without `source` it replicates the
/// selected configuration (paper section 2) with the given key and name; with `source` it is that
/// configuration, whole (this is also the inverse of RemoveConfigurationOp).
struct AddConfigurationOp {
  int index = -1;
  Vec3 key{0, 0, 1};
  std::string name;
  std::optional<Configuration> source;
  /// Configuration to select afterwards; unset: the selection keeps pointing at the same one.
  std::optional<int> select;
  bool operator==(const AddConfigurationOp&) const = default;
};

struct RemoveConfigurationOp {
  int index = 0;
  bool operator==(const RemoveConfigurationOp&) const = default;
};

struct SelectConfigurationOp {
  int index = 0;
  bool operator==(const SelectConfigurationOp&) const = default;
};

struct SetKeyDirectionOp {
  int config = 0;
  Vec3 key{0, 0, 1};
  bool operator==(const SetKeyDirectionOp&) const = default;
};

struct SetParameterisationOp {
  int config = 0;
  Parameterisation parameterisation = Parameterisation::Polar;
  bool operator==(const SetParameterisationOp&) const = default;
};

struct RenameConfigurationOp {
  int config = 0;
  std::string name;
  bool operator==(const RenameConfigurationOp&) const = default;
};

// ---- scene ----------------------------------------------------------------------------------

struct SetDiffuseOp {
  Rgb color{0.18, 0.18, 0.18};
  bool operator==(const SetDiffuseOp&) const = default;
};

struct SetLightsOp {
  std::vector<DirectionalLight> lights;
  bool operator==(const SetLightsOp&) const = default;
};

struct SetMeshOp {
  std::string mesh;
  bool operator==(const SetMeshOp&) const = default;
};

struct SetCameraOp {
  Camera camera;
  bool operator==(const SetCameraOp&) const = default;
};

struct SetBackgroundOp {
  Rgb color{0, 0, 0};
  bool operator==(const SetBackgroundOp&) const = default;
};

struct SetTangentRotationOp {
  double degrees = 0;  ///< Scene::tangentRotation, in [-360, 360]
  bool operator==(const SetTangentRotationOp&) const = default;
};

// ---- the whole document ---------------------------------------------------------------------

/// Sets everything a version holds at once: the description, the scene and the highlight (its
/// configurations, layers and selection), as a document of its own would hold them; the name
/// (the document list's, renamed without a version) and the version stay. Validated as a
/// document is (validateDocument), and set as given (keys as a document holds them, like a
/// replaced document's): it is its own effect. Its inverse is the set-document of what it
/// replaced, so it is one undoable step: the server restores an earlier version with it
/// (POST /api/docs/{id}/versions/{v}/restore).
struct SetDocumentOp {
  std::string description;
  Scene scene;
  Highlight highlight;
  bool operator==(const SetDocumentOp&) const = default;
};

using Op = std::variant<SketchFitOp, EditControlPointOp, ScaleCurveOp, ResampleCurveOp, SetCurvesOp,
                        BrushStrokeOp, GradientOp, FilterOp, SetLayerOp, RestoreTilesOp,
                        AddConfigurationOp, RemoveConfigurationOp, SelectConfigurationOp,
                        SetKeyDirectionOp, SetParameterisationOp, RenameConfigurationOp,
                        SetDiffuseOp, SetLightsOp, SetMeshOp, SetCameraOp, SetBackgroundOp,
                        SetTangentRotationOp, SetDocumentOp>;

/// The op's wire name ("sketch-fit", "brush-stroke", ...), stable forever (protocol.md).
const char* opKindName(const Op& op);

/// What applying an op did.
struct AppliedOp {
  Op inverse;                    ///< applying it restores the previous document exactly
  std::optional<FitReport> fit;  ///< set for sketch-fit
};

/// Checks an op against a document without changing it. Pointers are relative to the op
/// ("/points/3", "/config").
std::vector<Problem> validateOp(const Document& doc, const Op& op);

/// Validates and applies an op; on success increments doc.version and returns the inverse. On
/// failure the document is unchanged.
Result<AppliedOp> applyOp(Document& doc, const Op& op, const FitOptions& fitOptions = {});

/// What an applied op did, as plain data: the op that sets exactly the values `op` changed, read
/// from the document after it (`after`). Shape ops become set-curves, paint ops restore-tiles of
/// the tiles they changed (the tiles their inverse saved), an add-configuration without a source
/// one with the configuration it made; every other op is its own effect. Applying the effect to
/// the document before the op gives the document after it, bit for bit, with no fit and no
/// rasterisation: what a client that mirrors the document (the studio) applies.
Op effectOf(const Document& after, const Op& op, const Op& inverse);

}  // namespace glint
