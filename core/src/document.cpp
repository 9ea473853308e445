#include "glint/core/document.h"

namespace glint {

Configuration makeConfiguration(std::string name, Vec3 key, int angleCount, double radius,
                                int layerSize, Rgb color, double intensity) {
  Configuration c;
  c.name = std::move(name);
  c.key = key;
  c.points = circlePoints(angleCount, radius);
  c.color = ColorLayer(layerSize, layerSize, ColorTexel(color));
  c.intensity = IntensityLayer(layerSize, layerSize, static_cast<float>(intensity));
  return c;
}

}  // namespace glint
