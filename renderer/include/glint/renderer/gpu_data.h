// The GL-free half of the renderer: a document packed into the arrays and values the shaders
// read (shaders/highlight.frag), built and tested without a context. The paper's layout: the
// control points of every configuration in one float texture (one row per configuration, one
// texel per control point), the layers in one texture array (one slice per configuration).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec4.hpp>

#include "glint/core/document.h"
#include "glint/core/layer_storage.h"

namespace glint::renderer {

struct GpuHighlight {
  int pointCount = 0;
  int configCount = 0;
  /// A shader storage buffer of vec4: segment i of configuration k (from control point i to
  /// i + 1) at k * pointCount + i, as the cubic's power-basis coefficients in the local
  /// parameter t, d(t) = c0 + c1 t + c2 t^2 + c3 t^3, converted from the Hermite form of
  /// polar_curve.h (c0 = rho_i, c1 = h tr_i, c2 = 3 (rho_{i+1} - rho_i) - h (2 tr_i + tl_{i+1}),
  /// c3 = 2 (rho_i - rho_{i+1}) + h (tr_i + tl_{i+1})). Blending stays linear in them, and a
  /// pixel reads one vec4 per configuration. Then pointCount entries (angle_i, 0, 0, 0).
  /// (Measured on llvmpipe: six texelFetch calls of an RGB32F texture per pixel cost more than
  /// the rest of the shader.)
  std::vector<float> curveValues;
  /// A storage buffer of vec2 (d_j, d_{j+1} - d_j), d_j the unclamped d_k(2 pi j / K), at
  /// k * lutSize + j (empty without a LUT): one read per configuration.
  int lutSize = 0;
  std::vector<float> lutValues;
  /// RGBA (colour, intensity) float texels, layerSize^2 per configuration, slice after slice,
  /// row 0 first (layer.h): the document's full layers (what a standalone shader export ships).
  int layerSize = 0;
  std::vector<float> layerTexels;
  /// What the renderer uploads: the layers in the size and format chooseLayerStorage() picks
  /// (layer_storage.h), and exactly its encodeLayers() bytes, one slice per configuration.
  /// gpuMemory() reports the same choice.
  LayerStorage layerStorage;
  std::vector<std::uint8_t> storedLayers;
  /// The described layers' gradients (encodeLayerParameters: a storage buffer of vec4, binding
  /// 2; empty when none is), and per configuration the shader's uLayerSource: (its texture
  /// slice or -1, the colour's source, the intensity's source, colour gradients + 8 x intensity
  /// gradients), a source being the first vec4 of its gradients in layerParameters, -1 for the
  /// texture or -2 for the constant (layer_storage.h LayerSource).
  std::vector<float> layerParameters;
  std::vector<glm::ivec4> layerSources;
  /// An upper bound of every configuration's d(theta), so of any blend of them: each Hermite
  /// segment is a cubic Bezier with control values rho_i, rho_i + h tr_i / 3, rho_{i+1} -
  /// h tl_{i+1} / 3, rho_{i+1}, and lies below the largest. A view farther than this from R is
  /// outside the curve for every light: the shader skips the blend and the curve there.
  float maxCurveRadius = 0;
  /// Per configuration: the uniform colour and intensity (used where a layer is not textured),
  /// or, for a described layer, its fill.
  std::vector<glm::vec4> constantLayers;
  /// Canonical blend: the local axis of each key.
  std::array<int, 3> canonicalAxis{0, 1, 2};
  /// General blend: stereographic keys, triangles and hull edges (blend.h).
  std::vector<glm::vec2> keyProjected;
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::array<int, 2>> hullEdges;
  /// General blend: key k receives the weight of key keyGroup[k] times keyShare[k] (keys closer
  /// than kKeyMergeAngle blend as one, blend.h); k and 1 for a key without neighbours.
  std::vector<int> keyGroup;
  std::vector<float> keyShare;
};

/// Most triangles and hull edges the shader's uniform arrays hold (16 keys need at most 29).
inline constexpr int kMaxBlendTriangles = 32;

/// Packs a (valid) highlight. `lutSize` 0 leaves the LUT empty. `storage` is passed to
/// chooseLayerStorage() (the default: reduced sides and 8 bits where one 8-bit step holds).
/// `sameLayers`, when given, is a packing of a highlight whose layers `h` shares (every layer
/// sharesStorageWith its counterpart, same parameterisations and options): its layout and bytes
/// are reused instead of chosen again (the choice costs milliseconds; a light or camera change
/// must not pay it).
GpuHighlight packHighlight(const Highlight& h, int lutSize, const StorageOptions& storage = {},
                           const GpuHighlight* sameLayers = nullptr);

/// True when every layer of `a` shares its texels and its description with the same layer of
/// `b` (layer.h) and the parameterisations and layer size agree: the stored layers of one serve
/// the other.
bool layersShared(const Highlight& a, const Highlight& b);

/// Bytes of one layer slice: the unit of re-upload when a paint op changes one configuration.
std::size_t layerSliceFloats(const GpuHighlight& g);

}  // namespace glint::renderer
