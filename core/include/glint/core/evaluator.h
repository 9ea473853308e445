// The reference evaluator: the highlight and the shaded colour for N, T, L, V and a document,
// in plain C++. It is the oracle for every shader test and for picking (paper section 3).
//
// Steps (docs/model.md), for unit N, T, L, V (inputs are normalised here):
//   1. local frame (T, B, N); l = L in that frame; weights w_k(l) (blend.h)
//   2. R = 2 (N.L) N - L; sketching-plane frame; (x, y, z), r, theta (frame.h)
//   3. blended curve per control point: rho = sum w_k rho_k, same for tangents; d = d(theta)
//   4. s = r / d; outside the curve (s >= 1) the highlight is 0
//   5. per configuration k, its parameterisation gives (u, v) -> layer space; colour and
//      intensity are each the weighted sum of the configurations' bilinear lookups
//   6. highlight = colour * intensity * fade, fade = smoothstep(0, w, N.L) * smoothstep(0, w, z)
//
// The fade (width kHorizonFadeWidth) is Glint's addition to the paper: without it the highlight
// would jump to zero where N.L or z crosses 0 (light on the horizon, a large curve seen edge on),
// and the plane frame's seam (frame.h) would be visible. With it the result is continuous in
// N, T, L and V everywhere except where the polar lookup meets the view exactly on R with a
// layer whose centre row varies with angle (theta is undefined there; theta = 0 is used).
//
// Shaded colour: sum over lights of light.color * (diffuse * max(N.L, 0) + highlight).
#pragma once

#include <array>
#include <vector>

#include "glint/core/blend.h"
#include "glint/core/document.h"
#include "glint/core/frame.h"
#include "glint/core/layer_storage.h"

namespace glint {

inline constexpr double kHorizonFadeWidth = 0.02;

/// World-space inputs at one shading point. Need not be normalised.
struct ShadingInputs {
  Vec3 normal{0, 0, 1};
  Vec3 tangent{1, 0, 0};
  Vec3 light{0, 0, 1};
  Vec3 view{0, 0, 1};
};

/// Everything known about one highlight evaluation (the pick info of paper section 3).
struct HighlightSample {
  Rgb highlight{0, 0, 0};  ///< colour * intensity * fade, linear RGB
  Rgb color{0, 0, 0};      ///< blended colour layer value (0 outside the curve)
  double intensity = 0;    ///< blended intensity layer value (0 outside the curve)
  double fade = 0;         ///< horizon fade factor in [0, 1]
  BlendWeights weights;
  int dominant = -1;  ///< configuration with the largest weight
  LocalFrame frame;
  SketchPlaneFrame planeFrame;
  PlaneCoords plane;
  double curveRadius = 0;  ///< blended d(theta)
  double s = 0;            ///< r / d(theta); the highlight is 0 for s >= 1
  bool inside = false;     ///< s < 1 and z > 0 and N.L > 0
  /// Per-configuration (u, v) (in that configuration's parameterisation) at this point.
  std::array<Vec2, kMaxConfigurations> uv{};
};

/// A highlight prepared for many evaluations: the blender (triangulation), the uniform-angle test
/// and which layers are uniform are computed once. Holds a reference: the highlight must outlive
/// the evaluator and stay unchanged while it is used.
struct EvaluatorOptions {
  /// 0: evaluate the Hermite exactly. K > 0: d_k(theta) from K uniform samples per configuration
  /// with linear interpolation (the twin of the shaders' LUT variant, the accuracy knob).
  int curveLutSize = 0;
};

class HighlightEvaluator {
 public:
  explicit HighlightEvaluator(const Highlight& highlight, EvaluatorOptions options = {});
  /// The twin of the GPU's layers: samples the texels `storage` keeps (layer_storage.h: the
  /// reduced, rounded slices encodeLayers() uploads, decoded as the GPU decodes them, with the
  /// same bilinear addressing at their own size) instead of the document's full layers, and
  /// evaluates the layers it describes from their descriptions at the lookup's layer-space point
  /// (evaluateDescription, as the shader does: no texel). Pass chooseLayerStorage(highlight) for
  /// what the renderer draws.
  HighlightEvaluator(const Highlight& highlight, EvaluatorOptions options,
                     const LayerStorage& storage);

  /// The LUT: lutSize samples of each configuration's unclamped d, at theta_j = 2pi j / K,
  /// configuration after configuration (empty without a LUT).
  const std::vector<double>& curveLut() const { return lut_; }
  int curveLutSize() const { return lutSize_; }

  /// Highlight colour only (the hot path: no pick info).
  Rgb highlight(const ShadingInputs& in) const;
  /// Highlight with full pick info.
  HighlightSample sample(const ShadingInputs& in) const;
  /// Highlight for a view given directly on the sketching plane, as the plane view shows it:
  /// `localLight` chooses the weights (and so the blended curve and layers), (x, y) is the plane
  /// point with r <= 1. Fade is 1.
  HighlightSample sampleOnPlane(Vec3 localLight, Vec2 planePoint) const;

  const KeyBlender& blender() const { return blender_; }

 private:
  void shadeOnPlane(HighlightSample& out, bool withPickInfo) const;

  // What each configuration's layers need, decided once (as the shader variants do): a uniform
  // layer is its constant, with no lookup.
  struct LayerPlan {
    bool colorUniform = false;
    bool intensityUniform = false;
    Rgb color{0};
    double intensity = 0;
  };

  const Highlight* highlight_;
  KeyBlender blender_;
  /// With a storage: the decoded slices (per configuration) and their size; a channel the
  /// storage does not hold is sampled from the document (it is uniform there).
  std::vector<DecodedSlice> stored_;  ///< per configuration (empty: no slice)
  int storedWidth_ = 0, storedHeight_ = 0;
  bool twin_ = false;  ///< constructed with a storage
  LayerStorage storage_;
  bool uniformAngles_ = true;
  std::vector<LayerPlan> plans_;
  int lutSize_ = 0;
  std::vector<double> lut_;
  /// The highlight's arrays agree in size (validated documents always do); when they do not,
  /// every evaluation returns no highlight instead of reading out of bounds.
  bool consistent_ = false;
};

/// The inputs with the tangent turned by the scene's tangentRotation about the normal (what
/// shade() and the shaders do before building the frame).
ShadingInputs withTangentRotation(const Scene& scene, ShadingInputs in);

/// Shaded colour of a point: sum over the scene's lights of
/// light.color * (diffuse * max(N.L, 0) + highlight(N, T, L, V)). `in.light` is ignored.
Rgb shade(const Scene& scene, const HighlightEvaluator& evaluator, const ShadingInputs& in);

/// (u, v) of a configuration for a point at normalised radius s and angle theta:
/// polar (s, theta / 2pi), Cartesian (0.5 + 0.5 s cos theta, 0.5 + 0.5 s sin theta).
Vec2 textureCoordinates(Parameterisation p, double s, double theta);

/// Inverse of textureCoordinates: (s, theta) for a configuration's (u, v).
Vec2 normalisedPolarFromTexture(Parameterisation p, Vec2 uv);

/// Layer-space point (a, b) of (u, v) (see layer.h) and the horizontal wrap mode.
Vec2 layerFromTexture(Parameterisation p, Vec2 uv);
HorizontalWrap layerWrap(Parameterisation p);

}  // namespace glint
