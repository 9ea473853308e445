#include "glint/core/memory.h"

namespace glint {

GpuMemoryReport gpuMemory(const Highlight& highlight, const LayerStorage& storage) {
  GpuMemoryReport r;
  const std::size_t configs = highlight.configs.size();
  // One vec4 of floats per segment and configuration, and one per angle.
  r.curveBytes = highlight.angles.size() * (configs + 1) * 4 * sizeof(float);
  // What the texture holds (a described layer is not textured).
  r.colorTextured =
      storage.channels == LayerChannels::Color || storage.channels == LayerChannels::ColorIntensity;
  r.intensityTextured = storage.channels == LayerChannels::Intensity ||
                        storage.channels == LayerChannels::ColorIntensity;
  r.storage = storage;
  r.layerBytes = static_cast<std::size_t>(storage.sliceCount()) * storage.sliceBytes();
  r.parameterBytes = encodeLayerParameters(highlight, storage).size() * sizeof(float);
  return r;
}

GpuMemoryReport gpuMemory(const Highlight& highlight) {
  return gpuMemory(highlight, chooseLayerStorage(highlight));
}

}  // namespace glint
