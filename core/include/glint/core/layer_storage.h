// How a highlight's layers are stored on the GPU: the smallest texture whose bilinear lookup stays
// within a stated error of the document's full-resolution layers everywhere in layer space.
//
// The document keeps every layer at layerSize x layerSize float texels (layer.h). The GPU needs
// less: a layer that varies along one axis only (the linear gradients of the paper's examples)
// loses nothing at width 1; a smooth one survives halving; values <= 1 fit in 8 bits where their
// rounding is invisible, and a described layer needs no texel at all (below). chooseLayerStorage()
// picks, per highlight, one texture for the configurations that need one (one texture-array
// slice each, as the shaders read them):
//
//   channels   what the texture holds: colour and intensity (RGBA), colour only (RGBA, alpha
//              the configuration's constant intensity) or intensity only (one channel, read as
//              alpha through the texture swizzle); none when no layer is textured (uniform
//              layers' values are uniforms, described layers' gradients parameters).
//   precision  Half: 16-bit floats (RGBA16F, R16F; HDR values kept). Unorm8: 8 bits per
//              channel, colour sRGB-encoded (SRGB8_ALPHA8: the GPU decodes to linear before it
//              filters), intensity linear (the alpha of SRGB8_ALPHA8, or R8).
//   width, height  from the ladder layerSize, ceil(layerSize / 2), ceil(layerSize / 4), ..., 1,
//              each axis on its own. Texel (i, j) of the reduced layer is the full layer's
//              bilinear lookup at the reduced texel's centre ((i + 0.5) / width, (j + 0.5) /
//              height) (layer.h's addressing, the configuration's wrap), then rounded to the
//              precision.
//
// The error bound. For a candidate and every layer the shader reads from the texture (the stored
// channels of the sliced configurations whose source is the texture: see below), the error is
//   E = max over the layer space a lookup reads of |p(stored(a, b)) - p(full(a, b))|,
// stored and full being the two bilinear lookups (the stored one of the decoded texels, as the
// GPU filters them), and p the sRGB encoding extended above 1 with slope 1 (p(x) = srgb(x) for
// x in [0, 1], 1 + (x - 1) above): an error in units of the 8-bit frame's code values, where an
// artist sees it, and no smaller than the linear error above 1. A polar layer is read
// everywhere; a Cartesian one only inside the disc of radius 1/2 about its centre (u, v = 1/2 +
// s/2 (cos, sin), s < 1: the corners are never seen). The maximum is taken where the
// difference peaks, not at samples: on each cell of the grid formed by both layers' texel
// centres (on each axis, the union of the two sets of centres) both lookups are bilinear, so
// their difference is bilinear and has its extremes at the cell's corners; beyond the outermost
// centres both are constant (clamp) or linear across the wrap (repeat). So E is evaluated at
// the union grid's points (for a Cartesian layer, the corners of every cell that meets the
// disc). That is exact for the linear difference; p is not linear, so between the points
// |p(stored) - p(full)| can exceed the corners' by the change of p's slope across one cell, a
// second-order term (a test samples 20,000 random points per layer and finds none above E).
//
// Which layers reach the texture at all. Each layer of each configuration is one of three
// sources (layerSource): a constant (a uniform layer: its value is a uniform, as always), a
// description (a layer whose Layer::description() is set: the shader evaluates gradient.h's
// fill and gradients from their parameters, encodeLayerParameters below, no texel at all), or
// the texture. Only textured layers decide the channels and are measured by E, and, as soon as
// one layer is described, only the configurations with a textured layer in a stored channel get
// a slice (`sliced`; slice i is the i-th of them): fig10's one painted colour layer takes one
// slice, not three. With no described layer the layout is the one before descriptions existed
// (a slice per configuration). StorageOptions::describe = false turns descriptions off (the
// price list's texture rungs).
//
// The choice: the candidate of fewest bytes with E <= tolerance (default one 8-bit step, 1/255),
// searched per precision by halving one axis while the bound holds, then the other, both
// orders, ties to Half. The full-size Half texture (the layout before this choice) is always
// allowed: it is the floor, whatever its half-float rounding. Deterministic, a pure function of
// the layers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "glint/core/document.h"

namespace glint {

enum class LayerChannels : std::uint8_t {
  None,            ///< every layer uniform: no texture
  Intensity,       ///< intensity only: one channel
  Color,           ///< colour only: RGBA, alpha the constant intensity
  ColorIntensity,  ///< RGBA: colour in RGB, intensity in A
};

/// "none", "intensity", "colour", "colour + intensity" (reports and benchmarks).
const char* toString(LayerChannels channels);

enum class TexelPrecision : std::uint8_t {
  Half,    ///< 16-bit float per channel
  Unorm8,  ///< 8 bits: colour sRGB-encoded, intensity linear
};

/// Where the shader takes one layer of one configuration from (see the header comment).
enum class LayerSource : std::uint8_t {
  Constant,     ///< the uniform layer's value (GpuHighlight::constantLayers)
  Texture,      ///< the configuration's texture slice
  Description,  ///< evaluated from its vector description (encodeLayerParameters)
};

struct LayerStorage {
  LayerChannels channels = LayerChannels::None;
  TexelPrecision precision = TexelPrecision::Half;
  int width = 0;   ///< texels along a (0 without a texture)
  int height = 0;  ///< texels along b
  /// Bit k: configuration k's colour (intensity) layer is evaluated from its description.
  std::uint32_t colorDescribed = 0;
  std::uint32_t intensityDescribed = 0;
  /// Bit k: configuration k has a texture slice (all configurations when none is described and
  /// a channel is stored); its slice is the number of set bits below k.
  std::uint32_t sliced = 0;
  /// Where configuration k's layer comes from.
  LayerSource source(int config, LayerKind layer) const;
  /// Configuration k's slice, or -1 without one.
  int sliceOf(int config) const;
  int sliceCount() const;
  /// True when some layer is evaluated from its description (the shader's vector path).
  bool anyDescribed() const { return (colorDescribed | intensityDescribed) != 0; }
  /// Channels per texel as uploaded: 1 for Intensity, 4 for the RGBA layouts, 0 for None.
  int channelCount() const;
  std::size_t bytesPerTexel() const;
  /// One configuration's slice.
  std::size_t sliceBytes() const;
  bool operator==(const LayerStorage&) const = default;
};

/// One 8-bit step of the sRGB frame: the default bound.
inline constexpr double kDefaultStorageTolerance = 1.0 / 255;

struct StorageOptions {
  double tolerance = kDefaultStorageTolerance;  ///< bound on E (see above), in p units
  bool reduce = true;                           ///< allow sides below layerSize
  bool eightBit = true;                         ///< allow Unorm8
  bool describe = true;  ///< evaluate described layers from their parameters (else: texels)
};

/// What the layers need on the GPU (see the header comment). A highlight whose layers disagree
/// in size with layerSize (an invalid one) gets the full-size Half layout.
LayerStorage chooseLayerStorage(const Highlight& h, const StorageOptions& options = {});

/// The full-size Half layout: what every highlight took before the choice (the price list's
/// reference rung), or None when every layer is uniform.
LayerStorage fullLayerStorage(const Highlight& h);
/// The same with the sources and slices of `describe` (described layers evaluated from their
/// parameters): what the search starts from. Its channels, described masks and slices are the
/// choice's (only sides and precision are searched), so the renderer's feature set reads them
/// here without the search.
LayerStorage fullLayerStorage(const Highlight& h, bool describe);

/// The bytes uploaded for `storage`: the sliced configurations in order (one slice each), row 0
/// first, channels interleaved; Half as IEEE binary16 in host byte order, Unorm8 as bytes.
std::vector<std::uint8_t> encodeLayers(const Highlight& h, const LayerStorage& storage);

/// The shader's parameters of the described layers (a storage buffer of vec4, as floats):
/// configuration after configuration, colour then intensity, each described layer's gradients
/// in order, each gradient as
///   vec4(kind (0 linear, 1 radial, 2 angular), stop count n, opacity, 0),
///   vec4(start.x, start.y, end.x, end.y), then n x vec4(position, r, g, b)
/// (a layer's fill is its constant, GpuHighlight::constantLayers). Empty when nothing is
/// described. LayerParameterIndex says where each layer's gradients start.
std::vector<float> encodeLayerParameters(const Highlight& h, const LayerStorage& storage);
struct LayerParameterIndex {
  int colorOffset = -1;  ///< first vec4 of the colour layer's gradients; -1: not described
  int colorCount = 0;    ///< its gradients
  int intensityOffset = -1;
  int intensityCount = 0;
};
/// One entry per configuration, for encodeLayerParameters' layout.
std::vector<LayerParameterIndex> layerParameterIndex(const Highlight& h,
                                                     const LayerStorage& storage);

/// One configuration's slice as the GPU's filter reads it: the texels decoded to linear values
/// (sRGB to linear for Unorm8 colour, /255 for Unorm8 intensity, binary16 to float). A channel
/// the storage does not hold is left as an empty layer.
struct DecodedSlice {
  ColorLayer color;
  IntensityLayer intensity;
};
DecodedSlice decodeSlice(const std::uint8_t* slice, const LayerStorage& storage);

/// E of the header comment for `storage`, the largest over every layer read from the texture
/// (0 for None).
double storageError(const Highlight& h, const LayerStorage& storage);

/// p of the header comment: sRGB encoding, continued with slope 1 above 1.
double perceptualValue(double linear);

}  // namespace glint
