#include "glint/core/layer.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <type_traits>

namespace glint {

template <typename Texel>
bool Layer<Texel>::isUniform() const {
  const std::span<const Texel> all = texels();
  return std::all_of(all.begin(), all.end(), [&](const Texel& t) { return t == all.front(); });
}

template <typename Texel>
void Layer<Texel>::detach() {
  std::shared_ptr<Texel[]> own = std::make_shared_for_overwrite<Texel[]>(size_);
  std::copy_n(texels_.get(), size_, own.get());
  texels_ = std::move(own);
}

template class Layer<float>;
template class Layer<glm::vec3>;

namespace {

template <typename Texel>
Layer<Texel> resampledImpl(const Layer<Texel>& layer, int width, int height) {
  if (layer.width() == width && layer.height() == height) return layer;
  Layer<Texel> out(width, height, Texel(0));
  if (layer.empty()) return out;
  const std::span<Texel> texels = out.texels();  // once: at() would check per texel
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double a = (x + 0.5) / width;
      const double b = (y + 0.5) / height;
      Texel& t = texels[static_cast<std::size_t>(y) * width + x];
      if constexpr (std::is_same_v<Texel, float>) {
        t = static_cast<float>(sampleBilinear(layer, a, b, HorizontalWrap::Clamp));
      } else {
        t = Texel(sampleBilinear(layer, a, b, HorizontalWrap::Clamp));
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
