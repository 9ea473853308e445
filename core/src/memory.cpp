#include "glint/core/memory.h"

namespace glint {

GpuMemoryReport gpuMemory(const Highlight& highlight) {
  GpuMemoryReport r;
  const std::size_t configs = highlight.configs.size();
  // One vec4 of floats per segment and configuration, and one per angle.
  r.curveBytes = highlight.angles.size() * (configs + 1) * 4 * sizeof(float);
  for (const Configuration& c : highlight.configs) {
    r.colorTextured = r.colorTextured || !c.color.isUniform();
    r.intensityTextured = r.intensityTextured || !c.intensity.isUniform();
  }
  // One RGBA16F texel (colour + intensity) per layer texel and configuration.
  if (r.colorTextured || r.intensityTextured) {
    const std::size_t side = static_cast<std::size_t>(highlight.layerSize);
    r.layerBytes = configs * side * side * 8;
  }
  return r;
}

}  // namespace glint
