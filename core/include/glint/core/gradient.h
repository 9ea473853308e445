// Vectorial gradients (the paper's section 4: layers are "filled with vectorial gradients or
// painted"), written once: the parameter t(p) of a gradient at a layer-space point and the colour
// of its stops at t. The rasteriser (paint.cpp, the gradient op), the reference evaluator's
// analytic lookup of a described layer (evaluator.cpp) and the shader (shaders/highlight.frag,
// gradientParameter, a line-by-line GLSL copy, and gradientColor, the same interpolation summed
// segment by segment without an early return) all call these.
//
// A layer's vector description (LayerDescription) is its fill and an ordered list of layer-space
// gradients, each blended over what is below it with its opacity:
//   v_0(p) = fill,  v_{i+1}(p) = v_i(p) + (colour_i(t_i(p)) - v_i(p)) * opacity_i,
// the layer is v_n. Layer (layer.h) keeps a description beside its texels only while the texels
// are exactly the description rasterised at the texel centres (layer_description.h), so the GPU
// may evaluate v_n(p) from the few parameters instead of sampling texels.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/geometric.hpp>

#include "glint/core/types.h"

namespace glint {

enum class GradientKind { Linear, Radial, Angular };

struct GradientStop {
  double position = 0;  ///< 0 .. 1 along the gradient
  Rgb color{1, 1, 1};   ///< on the intensity layer, the grey value is color.r
  bool operator==(const GradientStop&) const = default;
};

/// A gradient's own parameters (GradientOp without its target: config, layer, space).
struct Gradient {
  GradientKind kind = GradientKind::Linear;
  Vec2 start{0, 0};
  Vec2 end{0, 1};
  std::vector<GradientStop> stops;  ///< sorted by position, at least one
  double opacity = 1;
  bool operator==(const Gradient&) const = default;
};

/// t at point p. Linear: the projection of p - start onto start->end over its squared length
/// (0 at start, 1 at end); radial: |p - start| / |end - start|; angular: the angle of p - start
/// measured counter-clockwise from the direction start->end, over 2pi, in [0, 1) (0 at start
/// itself). start != end (validated: the op refuses a gradient without a length).
inline double gradientParameter(GradientKind kind, Vec2 start, Vec2 end, Vec2 p) {
  const Vec2 axis = end - start;
  switch (kind) {
    case GradientKind::Linear:
      return glm::dot(p - start, axis) / glm::dot(axis, axis);
    case GradientKind::Radial:
      return glm::distance(p, start) / std::sqrt(glm::dot(axis, axis));
    case GradientKind::Angular: {
      const Vec2 d = p - start;
      return glm::dot(d, d) > 0
                 ? wrapAngle(std::atan2(d.y, d.x) - std::atan2(axis.y, axis.x)) / kTwoPi
                 : 0.0;
    }
  }
  return 0;
}

/// The stops' colour at t: linear interpolation in linear RGB between the two stops around t,
/// the first stop's colour before it, the last one's after (clamped). Of stops at one position
/// the later wins from there on (a hard edge).
inline Rgb gradientColor(const std::vector<GradientStop>& stops, double t) {
  if (t <= stops.front().position) return stops.front().color;
  if (t >= stops.back().position) return stops.back().color;
  for (std::size_t i = 0; i + 1 < stops.size(); ++i) {
    const GradientStop& a = stops[i];
    const GradientStop& b = stops[i + 1];
    if (t <= b.position) {
      const double span = b.position - a.position;
      const double f = span > 0 ? (t - a.position) / span : 1.0;
      return a.color + (b.color - a.color) * f;
    }
  }
  return stops.back().color;
}

/// Most gradients a described layer holds, and most stops each (a layer-space gradient past
/// these leaves the layer as texels only: layer_description.h). Four gradients of 16 stops are
/// at most 4 x (2 + 16) x 16 = 1,152 bytes of shader parameters (layer_storage.h), against
/// 131,072 for one 128 x 128 RGBA16F slice; the paper's examples need 1 gradient of at most 9.
inline constexpr std::size_t kMaxDescribedGradients = 4;
inline constexpr std::size_t kMaxDescribedStops = 16;

/// A layer's vector description (see the header comment). `Texel` is float (intensity, which
/// reads a stop's grey from color.r) or glm::vec3 (linear RGB).
template <typename Texel>
struct LayerDescription {
  Texel fill{};
  std::vector<Gradient> gradients;
  bool operator==(const LayerDescription&) const = default;
};

/// True when a description is within kMaxDescribedGradients and kMaxDescribedStops.
template <typename Texel>
bool withinDescriptionLimits(const LayerDescription<Texel>& d) {
  if (d.gradients.size() > kMaxDescribedGradients) return false;
  for (const Gradient& g : d.gradients)
    if (g.stops.empty() || g.stops.size() > kMaxDescribedStops) return false;
  return true;
}

}  // namespace glint
