// What the GPU holds per highlight (the paper, section 4: "less than 40 KB" for 20 to 60
// control points and 3 configurations).
//
// Glint's layout: control points as RGB32F texels (radius, left and right tangent), one row per
// configuration; layers in one RGBA8 2D texture array, colour in sRGB8 (decoded to linear by the
// GPU) and intensity in alpha, one slice per configuration, layerSize^2 texels each. A layer that
// is uniform in every configuration costs no texture at all (its value becomes a uniform).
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
