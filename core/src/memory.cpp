#include "glint/core/memory.h"

namespace glint {

GpuMemoryReport gpuMemory(const Highlight& highlight) {
  GpuMemoryReport r;
  const std::size_t configs = highlight.configs.size();
  // RGB32F: radius, tangentLeft, tangentRight per control point and configuration.
  r.curveBytes = highlight.angles.size() * configs * 3 * sizeof(float);
  for (const Configuration& c : highlight.configs) {
    r.colorTextured = r.colorTextured || !c.color.isUniform();
    r.intensityTextured = r.intensityTextured || !c.intensity.isUniform();
  }
  // One RGBA8 texel (sRGB colour + linear intensity) per layer texel and configuration.
  if (r.colorTextured || r.intensityTextured) {
    const std::size_t side = static_cast<std::size_t>(highlight.layerSize);
    r.layerBytes = configs * side * side * 4;
  }
  return r;
}

}  // namespace glint
