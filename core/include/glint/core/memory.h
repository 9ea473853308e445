// What the GPU holds per highlight (the paper, section 4: "less than 40 KB" for 20 to 60
// control points and 3 configurations).
//
// Glint's layout (renderer/include/glint/renderer/gpu_data.h): each curve segment as one vec4 of
// float coefficients in a storage buffer, per configuration, plus one vec4 per angle; layers in
// one 2D texture array, one slice per configuration that has a textured layer, in the size and
// format chooseLayerStorage() picks (layer_storage.h: reduced sides and 8-bit texels where the
// error bound allows); a described layer (layer_description.h) as its gradients' parameters in a
// storage buffer (encodeLayerParameters), no texel; a uniform layer costs nothing (its value is
// a uniform, as are the per-configuration sources and slices: uniforms are not counted). The
// renderer uploads exactly encodeLayers() and encodeLayerParameters() of that choice, so these
// are its bytes.
#pragma once

#include <cstddef>

#include "glint/core/document.h"
#include "glint/core/layer_storage.h"

namespace glint {

struct GpuMemoryReport {
  std::size_t curveBytes = 0;
  std::size_t layerBytes = 0;      ///< the texture: sliceCount() slices of the stored layers
  std::size_t parameterBytes = 0;  ///< the described layers' gradients (encodeLayerParameters)
  std::size_t totalBytes() const { return curveBytes + layerBytes + parameterBytes; }
  bool colorTextured = false;
  bool intensityTextured = false;
  LayerStorage storage;  ///< the layer texture's channels, precision and size
};

/// The bytes for `storage` (the renderer's choice by default).
GpuMemoryReport gpuMemory(const Highlight& highlight, const LayerStorage& storage);
GpuMemoryReport gpuMemory(const Highlight& highlight);

}  // namespace glint
