// Animated WebP: the turntables of the review REST routes (server/src/review_renders.cpp), through
// libwebp's own animation API (WebPAnimEncoder in libwebpmux, WebPAnimDecoder in libwebpdemux).
// Lossy frames at the stream's quality; the encoder stores each frame as a full frame or as the
// rectangle that changed, whichever is smaller, so a turntable's still background costs little.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "glint/core/result.h"
#include "glint/renderer/image.h"

namespace glint::renderer {

struct AnimationOptions {
  int frameMs = 40;    ///< how long each frame shows (1 to 65535 ms)
  float quality = 80;  ///< 0..100, lossy
  int webpMethod = 2;  ///< 0..6, libwebp's -m: speed against size
};

/// Encodes `frames` (at least one, all the same size, opaque or not) as one looping animated
/// WebP. Problems name "/frames", "/frameMs", "/quality" or "/webpMethod".
Result<std::vector<std::uint8_t>> encodeAnimatedWebp(std::span<const ImageRgba8> frames,
                                                     const AnimationOptions& options);

/// Every frame of a WebP (animated or still) as a full RGBA canvas, in order, with how long
/// each shows. Checked against `limits` (per frame) before any pixel is allocated.
struct DecodedAnimation {
  std::vector<ImageRgba8> frames;
  std::vector<int> durationsMs;
  int loopCount = 0;  ///< 0: forever
};
Result<DecodedAnimation> decodeAnimatedWebp(std::span<const std::uint8_t> bytes,
                                            const ReadLimits& limits = {});

}  // namespace glint::renderer
