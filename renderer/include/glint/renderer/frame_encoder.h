// Encoding rendered frames for the browser: WebP through libwebp's advanced API, JPEG and PNG
// through OpenImageIO's in-memory output. One call encodes one frame on the calling thread
// (libwebp's own threads stay off); calls on different threads are independent.
//
// What to send when: docs/performance.md, section "Encoding", measures every option here on a
// synthetic render and concludes which to stream while the picture moves and which to send once
// when it rests.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "glint/core/result.h"
#include "glint/renderer/image.h"

namespace glint::renderer {

enum class FrameFormat { WebpLossy, WebpLossless, Jpeg, Png };

/// "webp-lossy", "webp-lossless", "jpeg", "png".
const char* frameFormatName(FrameFormat format);

struct EncodeOptions {
  FrameFormat format = FrameFormat::WebpLossy;
  float quality = 75;     ///< 0..100: WebP lossy and JPEG quality (JPEG uses at least 1)
  int webpMethod = 4;     ///< 0..6: WebP lossy speed/size trade-off (0 fastest), libwebp's -m
  int losslessLevel = 6;  ///< 0..9: WebP lossless preset (libwebp's -z) or PNG's zlib level
};

/// Checks the image (non-empty, pixels.size() == width * height * 4) and the options, then
/// encodes. Problems carry pointers: "/width", "/height", "/pixels", "/quality", "/webpMethod",
/// "/losslessLevel". WebP is limited to 16383 x 16383 pixels, JPEG and PNG to 65535.
/// An image that is opaque everywhere is encoded without alpha (RGB); otherwise alpha is kept
/// (WebP, PNG) or dropped (JPEG). WebP lossless keeps the RGB of transparent pixels (exact).
Result<std::vector<std::uint8_t>> encodeFrame(const ImageRgba8& image,
                                              const EncodeOptions& options);

/// Decodes a WebP (lossy or lossless) into RGBA. Dimensions are checked against limits before
/// the pixels are allocated; anything that is not a complete WebP gives a Problem.
Result<ImageRgba8> decodeWebp(std::span<const std::uint8_t> bytes, const ReadLimits& limits = {});

/// Peak signal-to-noise ratio over R, G and B (alpha ignored), 10 log10(255^2 / MSE), in dB.
/// +infinity for identical colour, NaN when the sizes differ or an image is empty or malformed.
double psnr(const ImageRgba8& a, const ImageRgba8& b);

}  // namespace glint::renderer
