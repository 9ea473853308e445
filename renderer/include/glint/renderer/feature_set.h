// What a shader variant simulates: only the features a document uses (the product promise
// "simulate only the effects a scene calls for"). A small pure value, computed from a document
// and the view, canonicalised, turned into #defines in exactly one function (shaderDefines), and
// used as the key of the program cache. Structural choices live here; anything a slider moves
// (light direction, camera, colours, curve values) is a uniform and never recompiles.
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
  bool colorTextured = false;       ///< some configuration's colour layer is not uniform
  bool intensityTextured = false;   ///< some configuration's intensity layer is not uniform
  bool diffuse = true;              ///< the diffuse term (off when the diffuse colour is black)
  int lightCount = 1;               ///< 1..kMaxLights (Model view); Plane views use one light
  bool uniformAngles = true;        ///< control points at 2pi i / n: O(1) segment lookup

  bool operator==(const FeatureSet&) const = default;
};

struct RenderKnobs {
  ViewCode view = ViewCode::Model;
  CurveCode curve = CurveCode::Exact;
};

/// The features of a document for a view. The result is canonical.
FeatureSet featuresOf(const Document& doc, const RenderKnobs& knobs);

/// Drops what a view does not use (the G-buffer and the baseline have no highlight, the plane
/// view has no diffuse term and one light), so equal programs get equal keys.
FeatureSet canonical(FeatureSet f);

/// True when the set describes a program that can exist (counts in range, mask within count).
bool isValid(const FeatureSet& f);

/// Every valid, canonical feature set over the structural axes (views, blend codes, curve codes,
/// 1, 2, 3 and 16 configurations, Cartesian masks none / first / first three, each layer
/// textured or not, diffuse on and off, uniform angles or not, 1 and 8 lights), each once: what
/// the variant tests compile and key. The render tests also compare a seeded sample of documents
/// combining every axis (each count 1 to 16, random masks, 1 to 8 lights) with the reference.
std::vector<FeatureSet> enumerateFeatureSets();

/// A stable text key, e.g. "model/canonical/exact/c3/cart0/ct1/it1/d1/l1/u1".
std::string cacheKey(const FeatureSet& f);

/// The #define block for a variant: the only place features become shader source.
std::string shaderDefines(const FeatureSet& f);

}  // namespace glint::renderer
