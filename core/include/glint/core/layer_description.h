// A layer's vector description (gradient.h) against its texels: the rasteriser, and the only
// functions that set Layer::description() (layer.h's invariant: the texels are exactly the
// description rasterised).
//
// Rasterising: texel (x, y) of a size x size layer sits at layer-space p = ((x + 0.5) / size,
// (y + 0.5) / size) (layer.h); it starts at the fill and each gradient in turn blends its
// colour at t(p) over it with its opacity (blendGradient below, in the texel's own type: float
// for intensity, which reads a stop's grey from color.r, glm::vec3 for colour). paint.cpp's
// gradient op runs the same per-texel code, so a layer-space gradient appended to a described
// layer gives, bit for bit, the texels of the longer description.
//
// Which ops keep a description (ops.h): a fill (a uniform layer, e.g. set-layer of one pixel)
// is the description of no gradient; a layer-space gradient on a uniform or described layer
// appends itself, within kMaxDescribedGradients and kMaxDescribedStops (past them the layer is
// texels only, the same texels); every other write (a brush, a plane-space gradient, a filter,
// set-layer, an import, restore-tiles) drops it, unless the restore-tiles names the description
// the restored layer has (the inverse of a paint op on a described layer, and the effect of a
// gradient, carry it, so undo and loading a log bring it back).
#pragma once

#include <optional>

#include <glm/vec3.hpp>

#include <vector>

#include "glint/core/gradient.h"
#include "glint/core/layer.h"
#include "glint/core/result.h"

namespace glint {

using ColorDescription = LayerDescription<glm::vec3>;
using IntensityDescription = LayerDescription<float>;

/// One gradient's colour `g` blended over a texel with `opacity` (the gradient op's blend).
inline glm::vec3 blendGradient(glm::vec3 texel, const Rgb& g, double opacity) {
  return glm::vec3(Rgb(texel) + (g - Rgb(texel)) * opacity);
}
inline float blendGradient(float texel, const Rgb& g, double opacity) {
  return static_cast<float>(texel + (g.r - texel) * opacity);
}

/// The description rasterised into a size x size layer (the header comment); the result carries
/// the description.
ColorLayer rasterise(const ColorDescription& description, int size);
IntensityLayer rasterise(const IntensityDescription& description, int size);

/// The description's value at layer-space point p, exactly (in double, no texel): the fill,
/// then each gradient's colour at t(p) blended over it with its opacity (gradient.h). What the
/// shader computes for a described layer, and the CPU twin with it (evaluator.h); the texels
/// are this at their centres (up to their float rounding), and the bilinear lookup of them is
/// its reconstruction.
Rgb evaluateDescription(const ColorDescription& description, Vec2 p);
double evaluateDescription(const IntensityDescription& description, Vec2 p);

/// The description a layer-space gradient would extend: the layer's own, or the fill of a
/// uniform layer that has none; nullopt for a layer of texels only (or an empty one).
std::optional<ColorDescription> extensibleDescription(const ColorLayer& layer);
std::optional<IntensityDescription> extensibleDescription(const IntensityLayer& layer);

/// Gives the layer `description` when it is within the limits and its rasterisation equals the
/// layer's texels exactly (the layer square); otherwise the layer keeps no description. True
/// when it was set. The check rasterises texel by texel and stops at the first that differs
/// (size^2 texels times the gradients' stops when it holds).
bool describeIfExact(ColorLayer& layer, const ColorDescription& description);
bool describeIfExact(IntensityLayer& layer, const IntensityDescription& description);

/// Problems with a description as a value (pointers relative to it: "/fill",
/// "/gradients/0/end"): a fill finite and within [0, 1e4], at most kMaxDescribedGradients
/// gradients, each as a gradient op's parameters are judged with at most kMaxDescribedStops
/// stops. The decoder and restore-tiles refuse a description that fails them.
std::vector<Problem> validateDescription(const ColorDescription& description);
std::vector<Problem> validateDescription(const IntensityDescription& description);

/// Sets a description the caller has just rasterised the layer from (the gradient op: the texels
/// were the old description's and it blended the new gradient over them with blendGradient).
/// Outside the limits the layer keeps none.
void adoptDescription(ColorLayer& layer, ColorDescription description);
void adoptDescription(IntensityLayer& layer, IntensityDescription description);

}  // namespace glint
