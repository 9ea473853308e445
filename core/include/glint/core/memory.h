// What the GPU holds per highlight (the paper, section 4: "less than 40 KB" for 20 to 60
// control points and 3 configurations).
//
// Glint's layout (renderer/include/glint/renderer/gpu_data.h): each curve segment as one vec4 of
// float coefficients in a storage buffer, per configuration, plus one vec4 per angle; layers in
// one 2D texture array, one slice per configuration, in the size and format chooseLayerStorage()
// picks (layer_storage.h: reduced sides and 8-bit texels where the error bound allows). A layer
// that is uniform in every configuration costs no texture at all (its value becomes a uniform).
// The renderer uploads exactly encodeLayers() of that choice, so these are its bytes.
#pragma once

#include <cstddef>

#include "glint/core/document.h"
#include "glint/core/layer_storage.h"

namespace glint {

struct GpuMemoryReport {
  std::size_t curveBytes = 0;
  std::size_t layerBytes = 0;
  std::size_t totalBytes() const { return curveBytes + layerBytes; }
  bool colorTextured = false;
  bool intensityTextured = false;
  LayerStorage storage;  ///< the layer texture's channels, precision and size
};

/// The bytes for `storage` (the renderer's choice by default).
GpuMemoryReport gpuMemory(const Highlight& highlight, const LayerStorage& storage);
GpuMemoryReport gpuMemory(const Highlight& highlight);

}  // namespace glint
