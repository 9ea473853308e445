#include "glint/core/layer_description.h"

#include <memory>
#include <span>
#include <type_traits>
#include <utility>

#include <glm/geometric.hpp>

#include "checks.h"

namespace glint {

void checks::checkGradient(const Checker& c, Vec2 start, Vec2 end,
                           const std::vector<GradientStop>& stops, std::size_t maxStops,
                           double opacity) {
  if (!isFinite(start)) c.at("start").fail("must be finite numbers");
  if (!isFinite(end)) c.at("end").fail("must be finite numbers");
  if (isFinite(start) && isFinite(end) && !(glm::distance(start, end) > 1e-9))
    c.at("end").fail("must differ from start (the gradient needs a direction and a length)");
  if (stops.empty() || stops.size() > maxStops) {
    c.at("stops").fail("must hold between 1 and " + std::to_string(maxStops) + " stops");
  } else {
    for (std::size_t i = 0; i < stops.size(); ++i) {
      const Checker s = c.at("stops").at(i);
      if (s.at("position").number(stops[i].position, 0, 1) && i > 0 &&
          stops[i].position < stops[i - 1].position)
        s.at("position").fail("must not be less than the previous stop's position");
      s.at("color").color(stops[i].color);
    }
  }
  c.at("opacity").number(opacity, 0, 1);
}

namespace {

template <typename Texel>
Layer<Texel> rasteriseImpl(const LayerDescription<Texel>& d, int size) {
  Layer<Texel> out(size, size, d.fill);
  const std::span<Texel> texels = out.texels();  // once: at() checks per texel
  for (const Gradient& g : d.gradients)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const Vec2 p((x + 0.5) / size, (y + 0.5) / size);
        Texel& t = texels[static_cast<std::size_t>(y) * size + x];
        t = blendGradient(t, gradientColor(g.stops, gradientParameter(g.kind, g.start, g.end, p)),
                          g.opacity);
      }
  out.setDescriptionUnchecked(std::make_shared<const LayerDescription<Texel>>(d));
  return out;
}

template <typename Texel>
std::optional<LayerDescription<Texel>> extensibleImpl(const Layer<Texel>& layer) {
  if (const LayerDescription<Texel>* d = layer.description()) return *d;
  if (layer.empty() || !layer.isUniform()) return std::nullopt;
  return LayerDescription<Texel>{layer.texels().front(), {}};
}

template <typename Texel>
std::vector<Problem> validateImpl(const LayerDescription<Texel>& d) {
  std::vector<Problem> problems;
  const checks::Checker c(problems);
  if constexpr (std::is_same_v<Texel, float>) {
    c.at("fill").number(d.fill, 0, checks::kMaxTexelValue);
  } else {
    c.at("fill").color(Rgb(d.fill));
  }
  if (d.gradients.size() > kMaxDescribedGradients) {
    c.at("gradients")
        .fail("must hold at most " + std::to_string(kMaxDescribedGradients) + " gradients");
    return problems;
  }
  for (std::size_t i = 0; i < d.gradients.size(); ++i) {
    const Gradient& g = d.gradients[i];
    checks::checkGradient(c.at("gradients").at(i), g.start, g.end, g.stops, kMaxDescribedStops,
                          g.opacity);
  }
  return problems;
}

template <typename Texel>
bool describeImpl(Layer<Texel>& layer, const LayerDescription<Texel>& d) {
  if (!validateImpl(d).empty() || layer.empty() || layer.width() != layer.height()) {
    layer.setDescriptionUnchecked(nullptr);
    return false;
  }
  // The rasterisation texel by texel, each compared at once (a texel's value depends on its own
  // earlier values only, so this is rasteriseImpl's result bit for bit): a description that is
  // not the texels' is refused at its first differing texel, without a layer of its own.
  const int size = layer.width();
  const std::span<const Texel> texels = std::as_const(layer).texels();
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Vec2 p((x + 0.5) / size, (y + 0.5) / size);
      Texel v = d.fill;
      for (const Gradient& g : d.gradients)
        v = blendGradient(v, gradientColor(g.stops, gradientParameter(g.kind, g.start, g.end, p)),
                          g.opacity);
      if (!(v == texels[static_cast<std::size_t>(y) * size + x])) {
        layer.setDescriptionUnchecked(nullptr);
        return false;
      }
    }
  layer.setDescriptionUnchecked(std::make_shared<const LayerDescription<Texel>>(d));
  return true;
}

template <typename Texel>
void adoptImpl(Layer<Texel>& layer, LayerDescription<Texel> d) {
  layer.setDescriptionUnchecked(withinDescriptionLimits(d)
                                    ? std::make_shared<const LayerDescription<Texel>>(std::move(d))
                                    : nullptr);
}

}  // namespace

Rgb evaluateDescription(const ColorDescription& d, Vec2 p) {
  Rgb v(d.fill);
  for (const Gradient& g : d.gradients)
    v += (gradientColor(g.stops, gradientParameter(g.kind, g.start, g.end, p)) - v) * g.opacity;
  return v;
}
double evaluateDescription(const IntensityDescription& d, Vec2 p) {
  double v = d.fill;
  for (const Gradient& g : d.gradients)
    v += (gradientColor(g.stops, gradientParameter(g.kind, g.start, g.end, p)).r - v) * g.opacity;
  return v;
}

ColorLayer rasterise(const ColorDescription& description, int size) {
  return rasteriseImpl(description, size);
}
IntensityLayer rasterise(const IntensityDescription& description, int size) {
  return rasteriseImpl(description, size);
}
std::optional<ColorDescription> extensibleDescription(const ColorLayer& layer) {
  return extensibleImpl(layer);
}
std::optional<IntensityDescription> extensibleDescription(const IntensityLayer& layer) {
  return extensibleImpl(layer);
}
bool describeIfExact(ColorLayer& layer, const ColorDescription& description) {
  return describeImpl(layer, description);
}
bool describeIfExact(IntensityLayer& layer, const IntensityDescription& description) {
  return describeImpl(layer, description);
}
std::vector<Problem> validateDescription(const ColorDescription& description) {
  return validateImpl(description);
}
std::vector<Problem> validateDescription(const IntensityDescription& description) {
  return validateImpl(description);
}
void adoptDescription(ColorLayer& layer, ColorDescription description) {
  adoptImpl(layer, std::move(description));
}
void adoptDescription(IntensityLayer& layer, IntensityDescription description) {
  adoptImpl(layer, std::move(description));
}

}  // namespace glint
