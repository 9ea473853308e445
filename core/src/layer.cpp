#include "glint/core/layer.h"

#include <algorithm>
#include <cmath>

namespace glint {

template <typename Texel>
bool Layer<Texel>::isUniform() const {
  return std::all_of(texels_.begin(), texels_.end(),
                     [&](const Texel& t) { return t == texels_.front(); });
}

template class Layer<float>;
template class Layer<glm::vec3>;

namespace {

template <typename Texel>
Layer<Texel> resampledImpl(const Layer<Texel>& layer, int width, int height) {
  if (layer.width() == width && layer.height() == height) return layer;
  Layer<Texel> out(width, height, Texel(0));
  if (layer.empty()) return out;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double a = (x + 0.5) / width;
      const double b = (y + 0.5) / height;
      if constexpr (std::is_same_v<Texel, float>) {
        out.at(x, y) = static_cast<float>(sampleBilinear(layer, a, b, HorizontalWrap::Clamp));
      } else {
        out.at(x, y) = Texel(sampleBilinear(layer, a, b, HorizontalWrap::Clamp));
      }
    }
  }
  return out;
}

}  // namespace

IntensityLayer resampled(const IntensityLayer& layer, int width, int height) {
  return resampledImpl(layer, width, height);
}

ColorLayer resampled(const ColorLayer& layer, int width, int height) {
  return resampledImpl(layer, width, height);
}

}  // namespace glint
