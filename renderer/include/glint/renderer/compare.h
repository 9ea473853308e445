// Comparing two looks (two versions of a document) under the same light and camera, for review
// (GET /api/docs/{id}/compare, docs/protocol.md): both pictures, a heat map of their per-pixel
// difference, and its largest and mean value.
#pragma once

#include "glint/core/document.h"
#include "glint/core/result.h"
#include "glint/renderer/image.h"
#include "glint/renderer/renderer.h"

namespace glint::renderer {

struct PictureDifference {
  ImageRgba8 a, b;  ///< the two pictures (8-bit sRGB, row 0 on top)
  /// Per pixel d = max over R, G, B of |a - b| / 255, as a colour ramp: black (0), red, yellow,
  /// white (1), reaching white at d = 1/4 (a difference that large is plain to see).
  ImageRgba8 heat;
  double maxDifference = 0;   ///< max d over the pixels, 0 to 1
  double meanDifference = 0;  ///< mean d over every pixel
  int changedPixels = 0;      ///< pixels with d > 1/255 (more than one 8-bit step)
};

/// Draws `a` and `b` with the same request and measures their difference.
Result<PictureDifference> comparePictures(Renderer& renderer, const Document& a, const Document& b,
                                          const RenderRequest& request);

/// The difference of two pictures of one size (comparePictures' measure and heat map).
PictureDifference differenceOf(ImageRgba8 a, ImageRgba8 b);

enum class CompareLayout {
  Side,  ///< a | b | heat, side by side
  Heat,  ///< the heat map alone
  Wipe,  ///< a left of the wipe line, b right of it, the line itself drawn in white
};

/// One picture of a comparison; `wipe` (0 to 1) is where the wipe line is, across the width.
ImageRgba8 compareImage(const PictureDifference& d, CompareLayout layout, double wipe = 0.5);

}  // namespace glint::renderer
