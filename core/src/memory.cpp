#include "glint/core/memory.h"

namespace glint {

GpuMemoryReport gpuMemory(const Highlight& highlight, const LayerStorage& storage) {
  GpuMemoryReport r;
  const std::size_t configs = highlight.configs.size();
  // One vec4 of floats per segment and configuration, and one per angle.
  r.curveBytes = highlight.angles.size() * (configs + 1) * 4 * sizeof(float);
  for (const Configuration& c : highlight.configs) {
    r.colorTextured = r.colorTextured || !c.color.isUniform();
    r.intensityTextured = r.intensityTextured || !c.intensity.isUniform();
  }
  r.storage = storage;
  r.layerBytes = configs * storage.sliceBytes();
  return r;
}

GpuMemoryReport gpuMemory(const Highlight& highlight) {
  return gpuMemory(highlight, chooseLayerStorage(highlight));
}

}  // namespace glint
