// The two texture layers of a lighting configuration (paper section 4, "Texture Definition"):
// a colour layer (linear RGB) and an intensity layer (grey), multiplied at lookup.
//
// Storage is row-major, row 0 first, as float (what the GPU receives). Layer space: a point
// (a, b) in [0, 1]^2 with a along the rows (horizontal) and b across them (vertical); texel (i, j)
// has its centre at ((i + 0.5) / width, (j + 0.5) / height), exactly as OpenGL places texel
// centres, so the CPU lookup and the GPU's bilinear filter agree.
//
// How a configuration's (u, v) reaches layer space (paper section 4: "the horizontal axis ...
// represents the angular variation whereas the vertical axis represents the radial one"):
//   polar:     a = v = theta / 2pi (wraps around), b = u = s (clamped at the edges)
//   cartesian: a = u, b = v                          (both clamped at the edges)
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "glint/core/types.h"

namespace glint {

inline constexpr int kDefaultLayerSize = 128;
inline constexpr int kMinLayerSize = 1;
inline constexpr int kMaxLayerSize = 1024;

/// How the horizontal coordinate is addressed: wrapped (polar angle) or clamped.
enum class HorizontalWrap { Clamp, Repeat };

/// A 2D grid of texels. `Texel` is float (intensity) or glm::vec3 (linear RGB colour).
template <typename Texel>
class Layer {
 public:
  Layer() = default;
  Layer(int width, int height, Texel fill)
      : width_(width), height_(height), texels_(static_cast<std::size_t>(width) * height, fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return texels_.empty(); }
  std::size_t size() const { return texels_.size(); }

  Texel& at(int x, int y) { return texels_[index(x, y)]; }
  const Texel& at(int x, int y) const { return texels_[index(x, y)]; }
  std::span<Texel> texels() { return texels_; }
  std::span<const Texel> texels() const { return texels_; }

  /// True when every texel equals the first: the renderer then needs no texture fetch.
  bool isUniform() const;

  bool operator==(const Layer&) const = default;

 private:
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width_ + x; }

  int width_ = 0;
  int height_ = 0;
  std::vector<Texel> texels_;
};

using ColorTexel = glm::vec3;
using ColorLayer = Layer<ColorTexel>;
using IntensityLayer = Layer<float>;

extern template class Layer<float>;
extern template class Layer<glm::vec3>;

/// The four texels and weights of a bilinear lookup at layer-space (a, b), exactly as GL_LINEAR
/// with GL_REPEAT (horizontal, when `wrap` is Repeat) or GL_CLAMP_TO_EDGE picks them. Layers of
/// one highlight share their size, so one set of taps serves every configuration's layers.
struct BilinearTaps {
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  double fx = 0;  ///< weight of column x1
  double fy = 0;  ///< weight of row y1
};

namespace detail {
// One axis of GL_LINEAR addressing: texel centres at (i + 0.5) / size.
inline void axisTaps(double coord, int size, bool repeat, int& i0, int& i1, double& f) {
  // Coordinates come from finite plane values; clamp before the cast so nothing overflows.
  const double x = std::clamp(std::isfinite(coord) ? coord : 0.0, -2.0, 3.0) * size - 0.5;
  const double fl = std::floor(x);
  f = x - fl;
  int i = static_cast<int>(fl);
  if (repeat) {
    while (i < 0) i += size;
    while (i >= size) i -= size;
    i0 = i;
    i1 = i + 1 == size ? 0 : i + 1;
  } else {
    i0 = std::clamp(i, 0, size - 1);
    i1 = std::clamp(i + 1, 0, size - 1);
  }
}
}  // namespace detail

inline BilinearTaps bilinearTaps(int width, int height, double a, double b, HorizontalWrap wrap) {
  BilinearTaps t;
  detail::axisTaps(a, width, wrap == HorizontalWrap::Repeat, t.x0, t.x1, t.fx);
  detail::axisTaps(b, height, false, t.y0, t.y1, t.fy);
  return t;
}

inline double sampleTaps(const IntensityLayer& l, const BilinearTaps& t) {
  const double c00 = l.at(t.x0, t.y0), c10 = l.at(t.x1, t.y0);
  const double c01 = l.at(t.x0, t.y1), c11 = l.at(t.x1, t.y1);
  const double bottom = c00 + (c10 - c00) * t.fx;
  const double top = c01 + (c11 - c01) * t.fx;
  return bottom + (top - bottom) * t.fy;
}

inline Rgb sampleTaps(const ColorLayer& l, const BilinearTaps& t) {
  const Rgb c00(l.at(t.x0, t.y0)), c10(l.at(t.x1, t.y0));
  const Rgb c01(l.at(t.x0, t.y1)), c11(l.at(t.x1, t.y1));
  const Rgb bottom = c00 + (c10 - c00) * t.fx;
  const Rgb top = c01 + (c11 - c01) * t.fx;
  return bottom + (top - bottom) * t.fy;
}

/// Bilinear lookup at layer-space (a, b) (see BilinearTaps); 0 for an empty layer.
inline double sampleBilinear(const IntensityLayer& layer, double a, double b, HorizontalWrap wrap) {
  if (layer.empty()) return 0;
  return sampleTaps(layer, bilinearTaps(layer.width(), layer.height(), a, b, wrap));
}
inline Rgb sampleBilinear(const ColorLayer& layer, double a, double b, HorizontalWrap wrap) {
  if (layer.empty()) return Rgb(0);
  return sampleTaps(layer, bilinearTaps(layer.width(), layer.height(), a, b, wrap));
}

/// Resamples a layer to a new size (bilinear, clamped), e.g. when pixels of another size are set.
IntensityLayer resampled(const IntensityLayer& layer, int width, int height);
ColorLayer resampled(const ColorLayer& layer, int width, int height);

}  // namespace glint
