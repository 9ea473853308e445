// What the GPU holds per highlight (the paper, section 4: "less than 40 KB" for 20 to 60
// control points and 3 configurations).
//
// Glint's layout (renderer/include/glint/renderer/gpu_data.h): each curve segment as one vec4 of
// float coefficients in a storage buffer, per configuration, plus one vec4 per angle; layers in
// one RGBA16F 2D texture array (linear colour in RGB, intensity in A: half floats keep HDR
// values), one slice per configuration, layerSize^2 texels each. A layer that is uniform in every
// configuration costs no texture at all (its value becomes a uniform).
#pragma once

#include <cstddef>

#include "glint/core/document.h"

namespace glint {

struct GpuMemoryReport {
  std::size_t curveBytes = 0;
  std::size_t layerBytes = 0;
  std::size_t totalBytes() const { return curveBytes + layerBytes; }
  bool colorTextured = false;
  bool intensityTextured = false;
};

GpuMemoryReport gpuMemory(const Highlight& highlight);

}  // namespace glint
