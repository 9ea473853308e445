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

namespace glint::renderer {

struct GpuHighlight {
  int pointCount = 0;
  int configCount = 0;
  /// RGB32F, pointCount x (configCount + 1): (radius, tangentLeft, tangentRight) per control
  /// point and configuration; the last row holds the angles in x.
  std::vector<float> curveTexels;
  /// R32F, lutSize x configCount: unclamped d_k(2 pi j / K) (empty without a LUT).
  int lutSize = 0;
  std::vector<float> lutTexels;
  /// RGBA (colour, intensity) float texels, layerSize^2 per configuration, slice after slice,
  /// row 0 first (layer.h).
  int layerSize = 0;
  std::vector<float> layerTexels;
  /// An upper bound of every configuration's d(theta), so of any blend of them: each Hermite
  /// segment is a cubic Bezier with control values rho_i, rho_i + h tr_i / 3, rho_{i+1} -
  /// h tl_{i+1} / 3, rho_{i+1}, and lies below the largest. A view farther than this from R is
  /// outside the curve for every light: the shader skips the blend and the curve there.
  float maxCurveRadius = 0;
  /// Per configuration: the uniform colour and intensity (used where a layer is not textured).
  std::vector<glm::vec4> constantLayers;
  /// Canonical blend: the local axis of each key.
  std::array<int, 3> canonicalAxis{0, 1, 2};
  /// General blend: stereographic keys, triangles and hull edges (blend.h).
  std::vector<glm::vec2> keyProjected;
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::array<int, 2>> hullEdges;
};

/// Most triangles and hull edges the shader's uniform arrays hold (16 keys need at most 29).
inline constexpr int kMaxBlendTriangles = 32;

/// Packs a (valid) highlight. `lutSize` 0 leaves the LUT empty.
GpuHighlight packHighlight(const Highlight& h, int lutSize);

/// Bytes of one layer slice: the unit of re-upload when a paint op changes one configuration.
std::size_t layerSliceFloats(const GpuHighlight& g);

}  // namespace glint::renderer
