#include "glint/core/layer_storage.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include <glm/gtc/packing.hpp>

#include "glint/core/evaluator.h"

namespace glint {

namespace {

double srgbEncode(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

// GL's sRGB decode of an 8-bit code (the GPU decodes before filtering).
float srgbDecode8(std::uint8_t code) {
  const double c = code / 255.0;
  return static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

std::uint8_t srgbEncode8(float x) {
  return static_cast<std::uint8_t>(std::lround(srgbEncode(x) * 255.0));
}

std::uint8_t linearEncode8(float x) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(static_cast<double>(x), 0.0, 1.0) * 255));
}

std::uint16_t halfBits(float x) {
  return glm::packHalf1x16(x);
}
float halfValue(std::uint16_t bits) {
  return glm::unpackHalf1x16(bits);
}

bool hasColor(LayerChannels c) {
  return c == LayerChannels::Color || c == LayerChannels::ColorIntensity;
}
bool hasIntensity(LayerChannels c) {
  return c == LayerChannels::Intensity || c == LayerChannels::ColorIntensity;
}

bool layersMatch(const Highlight& h) {
  const std::size_t side = static_cast<std::size_t>(std::max(h.layerSize, 0));
  for (const Configuration& c : h.configs)
    if (c.color.width() != h.layerSize || c.intensity.width() != h.layerSize ||
        c.color.size() != side * side || c.intensity.size() != side * side)
      return false;
  return h.layerSize > 0;
}

// The sources of every layer, the channels the textured ones need and the sliced
// configurations (layer_storage.h), at full size and Half: the floor of the search.
LayerStorage baseStorage(const Highlight& h, bool describe) {
  LayerStorage s;
  bool color = false, intensity = false;
  for (std::size_t k = 0; k < h.configs.size() && k < 32; ++k) {
    const Configuration& c = h.configs[k];
    const std::uint32_t bit = 1u << k;
    const bool colorUniform = c.color.isUniform();
    const bool intensityUniform = c.intensity.isUniform();
    if (describe && !colorUniform && c.color.description()) s.colorDescribed |= bit;
    if (describe && !intensityUniform && c.intensity.description()) s.intensityDescribed |= bit;
    color = color || (!colorUniform && !(s.colorDescribed & bit));
    intensity = intensity || (!intensityUniform && !(s.intensityDescribed & bit));
  }
  s.channels = color && intensity ? LayerChannels::ColorIntensity
               : color            ? LayerChannels::Color
               : intensity        ? LayerChannels::Intensity
                                  : LayerChannels::None;
  if (s.channels == LayerChannels::None) return s;
  s.width = s.height = h.layerSize;
  for (std::size_t k = 0; k < h.configs.size() && k < 32; ++k) {
    const std::uint32_t bit = 1u << k;
    const Configuration& c = h.configs[k];
    const bool colorTextured =
        hasColor(s.channels) && !c.color.isUniform() && !(s.colorDescribed & bit);
    const bool intensityTextured =
        hasIntensity(s.channels) && !c.intensity.isUniform() && !(s.intensityDescribed & bit);
    // Without descriptions every configuration has its slice (the layout before them).
    if (!s.anyDescribed() || colorTextured || intensityTextured) s.sliced |= bit;
  }
  return s;
}

// One configuration's texels at the storage's size, before rounding: the full layers' bilinear
// lookups at the reduced texel centres (the full layers themselves at full size).
void reducedTexels(const Configuration& c, const LayerStorage& s, std::vector<glm::vec3>& color,
                   std::vector<float>& intensity) {
  const std::size_t n = static_cast<std::size_t>(s.width) * s.height;
  color.assign(n, glm::vec3(0));
  intensity.assign(n, 0.f);
  if (s.width == c.color.width() && s.height == c.color.height()) {
    std::copy(c.color.texels().begin(), c.color.texels().end(), color.begin());
    std::copy(c.intensity.texels().begin(), c.intensity.texels().end(), intensity.begin());
    return;
  }
  const HorizontalWrap wrap = layerWrap(c.parameterisation);
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const double a = (x + 0.5) / s.width, b = (y + 0.5) / s.height;
      const std::size_t i = static_cast<std::size_t>(y) * s.width + x;
      color[i] = glm::vec3(sampleBilinear(c.color, a, b, wrap));
      intensity[i] = static_cast<float>(sampleBilinear(c.intensity, a, b, wrap));
    }
}

void encodeSlice(const Configuration& c, const LayerStorage& s, std::uint8_t* out) {
  std::vector<glm::vec3> color;
  std::vector<float> intensity;
  reducedTexels(c, s, color, intensity);
  const int channels = s.channelCount();
  for (std::size_t i = 0; i < color.size(); ++i) {
    const float values[4] = {color[i].x, color[i].y, color[i].z, intensity[i]};
    const float* first = channels == 1 ? values + 3 : values;
    for (int ch = 0; ch < channels; ++ch) {
      const std::size_t at = i * static_cast<std::size_t>(channels) + static_cast<std::size_t>(ch);
      if (s.precision == TexelPrecision::Half) {
        const std::uint16_t bits = halfBits(first[ch]);
        std::memcpy(out + at * 2, &bits, 2);
      } else {
        // Colour channels of the RGBA layouts are sRGB-encoded; the alpha (intensity) is linear.
        const bool srgb = channels == 4 && ch < 3;
        out[at] = srgb ? srgbEncode8(first[ch]) : linearEncode8(first[ch]);
      }
    }
  }
}

// |p(a) - p(b)|, or any value <= `below` when it is no larger than that: p's slope is at most
// 12.92 (srgb's linear toe), so a linear difference within below / 12.92 needs no pow.
double perceptualError(double a, double b, double below) {
  const double linear = std::abs(a - b);
  if (std::isfinite(below) && linear * 12.92 <= below) return linear * 12.92;
  return std::abs(perceptualValue(a) - perceptualValue(b));
}

// The union of two sets of texel centres along one axis, sorted.
std::vector<double> unionCentres(int full, int reduced) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(full + reduced));
  for (int i = 0; i < full; ++i) out.push_back((i + 0.5) / full);
  if (reduced != full)
    for (int i = 0; i < reduced; ++i) out.push_back((i + 0.5) / reduced);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// E for one candidate; stops early (returning a value above `stop`) once it exceeds `stop`.
double errorOf(const Highlight& h, const LayerStorage& s, double stop) {
  if (s.channels == LayerChannels::None) return 0;
  const std::vector<double> as = unionCentres(h.layerSize, s.width);
  const std::vector<double> bs = unionCentres(h.layerSize, s.height);
  std::vector<std::uint8_t> slice(s.sliceBytes());
  double worst = 0;
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    const Configuration& c = h.configs[k];
    if (s.sliceOf(static_cast<int>(k)) < 0) continue;
    // Only the layers the shader reads from the slice count.
    const bool color = s.source(static_cast<int>(k), LayerKind::Color) == LayerSource::Texture;
    const bool intensity =
        s.source(static_cast<int>(k), LayerKind::Intensity) == LayerSource::Texture;
    encodeSlice(c, s, slice.data());
    const DecodedSlice stored = decodeSlice(slice.data(), s);
    const HorizontalWrap wrap = layerWrap(c.parameterisation);
    // The taps of both lookups along each axis, once (bilinear addressing is separable).
    const bool repeat = wrap == HorizontalWrap::Repeat;
    struct AxisTap {
      int i0 = 0, i1 = 0;
      double f = 0;
    };
    auto axis = [](const std::vector<double>& coords, int size, bool wraps) {
      std::vector<AxisTap> out(coords.size());
      for (std::size_t i = 0; i < coords.size(); ++i)
        detail::axisTaps(coords[i], size, wraps, out[i].i0, out[i].i1, out[i].f);
      return out;
    };
    const std::vector<AxisTap> fullA = axis(as, h.layerSize, repeat);
    const std::vector<AxisTap> storedA = axis(as, s.width, repeat);
    const std::vector<AxisTap> fullB = axis(bs, h.layerSize, false);
    const std::vector<AxisTap> storedB = axis(bs, s.height, false);
    auto taps = [](const AxisTap& a, const AxisTap& b) {
      BilinearTaps t;
      t.x0 = a.i0;
      t.x1 = a.i1;
      t.fx = a.f;
      t.y0 = b.i0;
      t.y1 = b.i1;
      t.fy = b.f;
      return t;
    };
    // A Cartesian layer is read only inside the disc of radius 1/2 about its centre (u, v =
    // 1/2 + s/2 (cos, sin), s < 1): the corners of every grid cell that meets the disc count,
    // the rest of the layer is never seen. Polar layers are read everywhere.
    const bool disc = c.parameterisation == Parameterisation::Cartesian;
    double gap = 0;
    for (const std::vector<double>* axisCoords : {&as, &bs})
      for (std::size_t i = 1; i < axisCoords->size(); ++i)
        gap = std::max(gap, (*axisCoords)[i] - (*axisCoords)[i - 1]);
    const double reach = 0.5 + std::sqrt(2.0) * gap;
    for (std::size_t t = 0; t < as.size() * bs.size(); ++t) {
      if (disc) {
        const double da = as[t % as.size()] - 0.5, db = bs[t / as.size()] - 0.5;
        if (da * da + db * db > reach * reach) continue;
      }
      const BilinearTaps full = taps(fullA[t % as.size()], fullB[t / as.size()]);
      const BilinearTaps reduced = taps(storedA[t % as.size()], storedB[t / as.size()]);
      if (color) {
        const Rgb f = sampleTaps(c.color, full);
        const Rgb g = sampleTaps(stored.color, reduced);
        for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, perceptualError(g[ch], f[ch], stop));
      }
      if (intensity) {
        const double f = sampleTaps(c.intensity, full);
        const double g = sampleTaps(stored.intensity, reduced);
        worst = std::max(worst, perceptualError(g, f, stop));
      }
      if (worst > stop) return worst;
    }
  }
  return worst;
}

// The ladder of sides: n, ceil(n / 2), ceil(n / 4), ..., 1.
std::vector<int> ladder(int n) {
  std::vector<int> out{n};
  while (out.back() > 1) out.push_back((out.back() + 1) / 2);
  return out;
}

}  // namespace

int LayerStorage::channelCount() const {
  switch (channels) {
    case LayerChannels::None:
      return 0;
    case LayerChannels::Intensity:
      return 1;
    case LayerChannels::Color:
    case LayerChannels::ColorIntensity:
      return 4;
  }
  return 0;
}

std::size_t LayerStorage::bytesPerTexel() const {
  return static_cast<std::size_t>(channelCount()) * (precision == TexelPrecision::Half ? 2 : 1);
}

std::size_t LayerStorage::sliceBytes() const {
  return static_cast<std::size_t>(std::max(width, 0)) *
         static_cast<std::size_t>(std::max(height, 0)) * bytesPerTexel();
}

double perceptualValue(double linear) {
  return linear > 1 ? linear : srgbEncode(linear);
}

LayerSource LayerStorage::source(int config, LayerKind layer) const {
  const std::uint32_t bit = config >= 0 && config < 32 ? 1u << config : 0;
  const bool described = (layer == LayerKind::Color ? colorDescribed : intensityDescribed) & bit;
  if (described) return LayerSource::Description;
  const bool stored = layer == LayerKind::Color ? hasColor(channels) : hasIntensity(channels);
  return stored && (sliced & bit) ? LayerSource::Texture : LayerSource::Constant;
}

int LayerStorage::sliceOf(int config) const {
  if (config < 0 || config >= 32 || !(sliced & (1u << config))) return -1;
  return std::popcount(sliced & ((1u << config) - 1u));
}

int LayerStorage::sliceCount() const {
  return channels == LayerChannels::None ? 0 : std::popcount(sliced);
}

LayerStorage fullLayerStorage(const Highlight& h) {
  return baseStorage(h, false);
}

LayerStorage fullLayerStorage(const Highlight& h, bool describe) {
  return baseStorage(h, describe);
}

LayerStorage chooseLayerStorage(const Highlight& h, const StorageOptions& options) {
  const LayerStorage full = baseStorage(h, options.describe);
  if (full.channels == LayerChannels::None || !layersMatch(h)) return full;
  const double tolerance = options.tolerance;
  LayerStorage best = full;
  // Both search orders meet the same candidates: each is checked once.
  std::vector<std::pair<LayerStorage, bool>> checked;
  auto passes = [&](const LayerStorage& s) {
    for (const auto& [candidate, ok] : checked)
      if (candidate == s) return ok;
    const bool ok = errorOf(h, s, tolerance) <= tolerance;
    checked.emplace_back(s, ok);
    return ok;
  };
  auto consider = [&](const LayerStorage& s) {
    const std::size_t bytes = s.sliceBytes(), bestBytes = best.sliceBytes();
    if (bytes < bestBytes || (bytes == bestBytes && s.precision == TexelPrecision::Half &&
                              best.precision != TexelPrecision::Half))
      best = s;
  };
  const std::vector<int> sides = ladder(h.layerSize);
  std::vector<TexelPrecision> precisions{TexelPrecision::Half};
  if (options.eightBit) precisions.push_back(TexelPrecision::Unorm8);
  for (TexelPrecision precision : precisions) {
    LayerStorage start = full;
    start.precision = precision;
    // Full-size Half is the floor and needs no check; anything else must pass.
    if (precision != TexelPrecision::Half && !passes(start)) continue;
    consider(start);
    if (!options.reduce) continue;
    for (bool widthFirst : {true, false}) {
      LayerStorage s = start;
      for (int axis = 0; axis < 2; ++axis) {
        int& side = (axis == 0) == widthFirst ? s.width : s.height;
        for (std::size_t k = 1; k < sides.size(); ++k) {
          const int keep = side;
          side = sides[k];
          if (!passes(s)) {
            side = keep;
            break;
          }
        }
      }
      consider(s);
    }
  }
  return best;
}

std::vector<std::uint8_t> encodeLayers(const Highlight& h, const LayerStorage& s) {
  std::vector<std::uint8_t> out(s.sliceBytes() * static_cast<std::size_t>(s.sliceCount()));
  if (s.channels == LayerChannels::None) return out;
  for (std::size_t k = 0; k < h.configs.size(); ++k)
    if (const int slice = s.sliceOf(static_cast<int>(k)); slice >= 0)
      encodeSlice(h.configs[k], s, out.data() + static_cast<std::size_t>(slice) * s.sliceBytes());
  return out;
}

namespace {

void appendGradients(const std::vector<Gradient>& gradients, std::vector<float>& out) {
  for (const Gradient& g : gradients) {
    out.insert(out.end(), {static_cast<float>(g.kind), static_cast<float>(g.stops.size()),
                           static_cast<float>(g.opacity), 0.f});
    out.insert(out.end(), {static_cast<float>(g.start.x), static_cast<float>(g.start.y),
                           static_cast<float>(g.end.x), static_cast<float>(g.end.y)});
    for (const GradientStop& stop : g.stops)
      out.insert(out.end(), {static_cast<float>(stop.position), static_cast<float>(stop.color.r),
                             static_cast<float>(stop.color.g), static_cast<float>(stop.color.b)});
  }
}

std::size_t gradientsVec4s(const std::vector<Gradient>& gradients) {
  std::size_t n = 0;
  for (const Gradient& g : gradients) n += 2 + g.stops.size();
  return n;
}

}  // namespace

std::vector<LayerParameterIndex> layerParameterIndex(const Highlight& h, const LayerStorage& s) {
  std::vector<LayerParameterIndex> out(h.configs.size());
  std::size_t at = 0;
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    const Configuration& c = h.configs[k];
    const int config = static_cast<int>(k);
    if (s.source(config, LayerKind::Color) == LayerSource::Description && c.color.description()) {
      out[k].colorOffset = static_cast<int>(at);
      out[k].colorCount = static_cast<int>(c.color.description()->gradients.size());
      at += gradientsVec4s(c.color.description()->gradients);
    }
    if (s.source(config, LayerKind::Intensity) == LayerSource::Description &&
        c.intensity.description()) {
      out[k].intensityOffset = static_cast<int>(at);
      out[k].intensityCount = static_cast<int>(c.intensity.description()->gradients.size());
      at += gradientsVec4s(c.intensity.description()->gradients);
    }
  }
  return out;
}

std::vector<float> encodeLayerParameters(const Highlight& h, const LayerStorage& s) {
  std::vector<float> out;
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    const Configuration& c = h.configs[k];
    const int config = static_cast<int>(k);
    if (s.source(config, LayerKind::Color) == LayerSource::Description && c.color.description())
      appendGradients(c.color.description()->gradients, out);
    if (s.source(config, LayerKind::Intensity) == LayerSource::Description &&
        c.intensity.description())
      appendGradients(c.intensity.description()->gradients, out);
  }
  return out;
}

DecodedSlice decodeSlice(const std::uint8_t* slice, const LayerStorage& s) {
  DecodedSlice out;
  if (s.channels == LayerChannels::None) return out;
  const int channels = s.channelCount();
  auto value = [&](std::size_t texel, int ch) {
    const std::size_t at =
        texel * static_cast<std::size_t>(channels) + static_cast<std::size_t>(ch);
    if (s.precision == TexelPrecision::Half) {
      std::uint16_t bits = 0;
      std::memcpy(&bits, slice + at * 2, 2);
      return halfValue(bits);
    }
    const bool srgb = channels == 4 && ch < 3;
    return srgb ? srgbDecode8(slice[at]) : static_cast<float>(slice[at] / 255.0);
  };
  if (hasColor(s.channels)) {
    out.color = ColorLayer(s.width, s.height, glm::vec3(0));
    const auto texels = out.color.texels();
    for (std::size_t i = 0; i < texels.size(); ++i)
      texels[i] = glm::vec3(value(i, 0), value(i, 1), value(i, 2));
  }
  if (hasIntensity(s.channels)) {
    out.intensity = IntensityLayer(s.width, s.height, 0.f);
    const auto texels = out.intensity.texels();
    for (std::size_t i = 0; i < texels.size(); ++i) texels[i] = value(i, channels == 1 ? 0 : 3);
  }
  return out;
}

double storageError(const Highlight& h, const LayerStorage& storage) {
  if (!layersMatch(h)) return std::numeric_limits<double>::infinity();
  return errorOf(h, storage, std::numeric_limits<double>::infinity());
}

const char* toString(LayerChannels channels) {
  switch (channels) {
    case LayerChannels::None:
      return "none";
    case LayerChannels::Intensity:
      return "intensity";
    case LayerChannels::Color:
      return "colour";
    case LayerChannels::ColorIntensity:
      return "colour + intensity";
  }
  return "?";
}

}  // namespace glint
