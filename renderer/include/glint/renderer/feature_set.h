// What a shader variant simulates: only the features a document uses (the product promise
// "simulate only the effects a scene calls for"). Two small pure values:
//
// - FeatureSet: what a document uses for a view, counts included (how many configurations and
//   lights, which configurations are Cartesian). Computed from a document and canonicalised.
// - ShaderVariant: the part of a FeatureSet that is compiled in (variantOf). The code paths
//   (blend, curve lookup, which layers are fetched and how, diffuse, one light or several) are
//   #defines, written in exactly one function (shaderDefines); the counts and the per-
//   configuration Cartesian mask are uniforms (uConfigCount, uLightCount, uCartesianMask) where
//   the code path does not fix them. So the set of programs is small enough to compile every one
//   of them in a test (enumerateShaderVariants), and every valid FeatureSet maps onto one.
//
// Structural choices live here; anything a slider moves (light direction, camera, colours, curve
// values) is a uniform and never recompiles.
//
// Like Filament's Variant: a key with a validity rule and pure functions, tested over every
// combination on the CPU (tests/render/feature_set_test.cpp) and compiled on llvmpipe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "glint/core/document.h"

namespace glint::renderer {

/// How configurations blend (the shader holds only the chosen code path).
enum class BlendCode : std::uint8_t {
  Single,     ///< one configuration: no blending code at all
  Canonical,  ///< the paper's keys T, B, N: squared direction cosines
  General,    ///< any keys: stereographic Delaunay barycentric (blend.h), hull fallback
};

/// How d(theta) is evaluated: exactly (the Hermite, as core) or from a lookup table of K samples
/// per configuration (the accuracy knob: bench/ reports its error and its time).
enum class CurveCode : std::uint8_t { Exact, Lut };

/// Which picture the program draws.
enum class ViewCode : std::uint8_t {
  Model,     ///< the 3D model, lit
  Plane,     ///< the sketching-plane view of the highlight for one light (paper Figure 3(a))
  GBuffer,   ///< normal, tangent, view direction, position per pixel (tests and picking)
  Baseline,  ///< a plain Blinn-Phong shader on the same mesh (the benchmark's yardstick)
  /// The model view's first pass where it is drawn in two (renderer.h, HighlightPasses): the
  /// diffuse term alone, and a stencil mark on the pixels where the highlight may be non-zero.
  Prepass,
};

struct FeatureSet {
  ViewCode view = ViewCode::Model;
  BlendCode blend = BlendCode::Single;
  CurveCode curve = CurveCode::Exact;
  int configCount = 1;              ///< 1..kMaxConfigurations (1 for Single, 3 for Canonical)
  std::uint32_t cartesianMask = 0;  ///< bit k: configuration k uses the Cartesian lookup
  bool colorTextured = false;       ///< some configuration's colour layer is in the texture
  bool intensityTextured = false;   ///< some configuration's intensity layer is in the texture
  /// Some layer is evaluated from its vector description (layer_storage.h LayerSource): the
  /// shader's parameter buffer, and per-configuration sources and slices (uLayerSource).
  bool describedLayers = false;
  bool diffuse = true;        ///< the diffuse term (off when the diffuse colour is black)
  int lightCount = 1;         ///< 1..kMaxLights (Model view); Plane views use one light
  bool uniformAngles = true;  ///< control points at 2pi i / n: O(1) segment lookup
  /// Model view and its prepass only: shaded full-screen from the surfaces a G-buffer view drew
  /// before (renderer.h, renderUnderLights) instead of from the mesh's interpolated attributes.
  bool fromSurfaces = false;

  bool operator==(const FeatureSet&) const = default;
};

struct RenderKnobs {
  ViewCode view = ViewCode::Model;
  CurveCode curve = CurveCode::Exact;
  /// Evaluate described layers from their parameters (StorageOptions::describe, the renderer's
  /// choice); false: every layer that is not uniform is textured, one slice per configuration
  /// (the layout a shader export ships with the full texels).
  bool describedLayers = false;
};

/// The features of a document for a view. The result is canonical.
FeatureSet featuresOf(const Document& doc, const RenderKnobs& knobs);

/// Drops what a view does not use (the G-buffer and the baseline have no highlight, the plane
/// view has no diffuse term and one light), so equal programs get equal keys.
FeatureSet canonical(FeatureSet f);

/// True when the set describes a program that can exist (counts in range, mask within count).
bool isValid(const FeatureSet& f);

/// A stable text description of a feature set, counts included, e.g.
/// "model/canonical/exact/c3/cart0/ct1/it1/d1/l1/u1" ("/v1" appended when layers are described,
/// "/s1" when shaded from surfaces).
std::string describe(const FeatureSet& f);

/// How a program fetches its configurations' layers.
enum class LayerLookup : std::uint8_t {
  None,       ///< no layer is textured (or the view draws no highlight): no texture fetch
  Polar,      ///< every configuration is polar
  Cartesian,  ///< every configuration is Cartesian
  Mixed,      ///< some of each: bit k of the uniform uCartesianMask chooses for configuration k
};

/// What a program is compiled with. The configuration count is fixed by the blend code where the
/// code fixes it (Single: 1, Canonical: 3) and is the uniform uConfigCount (2 to
/// kMaxConfigurations, arrays sized kMaxConfigurations) for General; one light is a constant,
/// several are the uniform uLightCount (arrays sized kMaxLights).
struct ShaderVariant {
  ViewCode view = ViewCode::Model;
  BlendCode blend = BlendCode::Single;
  CurveCode curve = CurveCode::Exact;
  LayerLookup lookup = LayerLookup::None;
  bool colorTextured = false;
  bool intensityTextured = false;
  bool describedLayers = false;  ///< GLINT_DESCRIBED_LAYERS: the vector path (FeatureSet)
  bool diffuse = true;
  bool severalLights = false;
  bool uniformAngles = true;
  bool fromSurfaces = false;  ///< GLINT_FROM_SURFACES: a full-screen pass over a G-buffer

  bool operator==(const ShaderVariant&) const = default;
};

/// The program of a valid, canonical feature set.
ShaderVariant variantOf(const FeatureSet& f);

/// Every program a valid feature set can need, each once: the variantOf image of every valid
/// canonical FeatureSet (views, blend and curve codes, every configuration count from 1 to
/// kMaxConfigurations with every Cartesian mask, each layer textured or not, described layers or
/// not, diffuse on and off,
/// 1 to kMaxLights lights, uniform angles or not, the model view and its prepass from the mesh or
/// from surfaces). What the variant tests compile and key; the
/// feature-set tests check that every valid FeatureSet lands in it.
std::vector<ShaderVariant> enumerateShaderVariants();

/// A stable text key of a program, the program cache's key, e.g.
/// "model/canonical/exact/polar/ct1/it1/d1/l1/u1" ("l+" for several lights, "/v1" appended for
/// the vector path, "/s1" for shading from surfaces).
std::string cacheKey(const ShaderVariant& v);

/// The #define block for a variant: the only place features become shader source.
std::string shaderDefines(const ShaderVariant& v);

}  // namespace glint::renderer
