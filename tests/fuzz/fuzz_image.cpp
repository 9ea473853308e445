// libFuzzer target: the image importer, as `POST /api/docs/{id}/layers/{config}/{layer}` runs it
// on an uploaded file (server/src/rest_server.cpp, uploadLayer).
//
// Feeds: the input as file bytes to renderer::readImageFromMemoryAt at the layer's size with the
// limits the REST route uses (the server's maxImageSide on both sides, 16 channels: OpenImageIO
// and libwebp behind it), as the route does, and to readImageFromMemory then resizeImage, which
// it must equal; then server::layerFromImage for the colour and the intensity layer, and
// core::applyOp of that set-layer op on a small document.
// Checks: nothing crashes, leaks or trips ASan/UBSan; a decoded image is within the limits and
// has width * height * 4 pixels; the resized one has the layer's size and no value outside the
// range of the source's (image.h's promise: the area mean when shrinking, bilinear when growing);
// reading at the layer's size gives the same bits and the file's own size; layerFromImage
// accepts it; an op that applies leaves a document that validates. A custom
// mutator recomputes the CRCs of a PNG's chunks after each mutation, so mutated PNGs get past the
// CRC check of image_io.cpp into libpng.
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>

#include "fuzz_util.h"
#include "glint/core/document.h"
#include "glint/core/ops.h"
#include "glint/core/polar_curve.h"
#include "glint/core/validate.h"
#include "glint/renderer/image.h"
#include "glint/server/exports.h"
#include "glint/server/session.h"

namespace fuzz = glint::fuzz;
namespace renderer = glint::renderer;

namespace {

const glint::Document& baseDocument() {
  static const glint::Document doc = [] {
    glint::Document d;
    d.name = "fuzz";
    d.highlight.layerSize = 32;
    d.highlight.angles = glint::uniformAngles(8);
    d.highlight.configs = {
        glint::makeConfiguration("normal", {0, 0, 1}, 8, 0.3, 32, {1, 1, 1}, 1.0)};
    return d;
  }();
  return doc;
}

std::uint32_t bigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

/// Rewrites the CRC of every complete chunk of a PNG (after the 8-byte signature).
void fixPngCrcs(std::uint8_t* data, std::size_t size) {
  static constexpr std::uint8_t kMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 || std::memcmp(data, kMagic, 8) != 0) return;
  std::size_t at = 8;
  while (size - at >= 12) {
    const std::uint32_t length = bigEndian32(data + at);
    if (length > size - at - 12) return;
    const auto crc = static_cast<std::uint32_t>(crc32_z(0, data + at + 4, std::size_t{length} + 4));
    std::uint8_t* out = data + at + 8 + length;
    for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
    at += std::size_t{length} + 12;
  }
}

/// Each channel of `resized` stays within that channel's range in `source` (when it is finite).
void checkWithinRange(const renderer::ImageRgbaF& source, const renderer::ImageRgbaF& resized) {
  for (int c = 0; c < 4; ++c) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (std::size_t i = static_cast<std::size_t>(c); i < source.pixels.size(); i += 4) {
      if (!std::isfinite(source.pixels[i])) return;
      lo = std::min(lo, source.pixels[i]);
      hi = std::max(hi, source.pixels[i]);
    }
    const float slack = 1e-5f * std::max({1.0f, std::fabs(lo), std::fabs(hi)});
    for (std::size_t i = static_cast<std::size_t>(c); i < resized.pixels.size(); i += 4) {
      const float v = resized.pixels[i];
      GLINT_FUZZ_CHECK(v >= lo - slack && v <= hi + slack,
                       "resized channel " + std::to_string(c) + " value " + std::to_string(v) +
                           " outside the source's [" + std::to_string(lo) + ", " +
                           std::to_string(hi) + "]");
    }
  }
}

}  // namespace

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t maxSize);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t maxSize, unsigned int) {
  size = LLVMFuzzerMutate(data, size, maxSize);
  fixPngCrcs(data, size);
  return size;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int side = glint::server::Limits{}.maxImageSide;
  const renderer::ReadLimits limits{side, side, static_cast<std::int64_t>(side) * side, 16};
  const std::span<const std::uint8_t> bytes(data, size);
  (void)renderer::sniffImageFileType(bytes);
  glint::Result<renderer::ImageRgbaF> image = renderer::readImageFromMemory(bytes, limits);
  if (!image) {
    GLINT_FUZZ_CHECK(!image.problems().empty(), "a failed read without a problem");
    return 0;
  }
  const renderer::ImageRgbaF& im = image.value();
  GLINT_FUZZ_CHECK(im.width >= 1 && im.height >= 1 && im.width <= side && im.height <= side,
                   "image of " + std::to_string(im.width) + " x " + std::to_string(im.height) +
                       " beyond the limits");
  GLINT_FUZZ_CHECK(im.pixels.size() == static_cast<std::size_t>(im.width) * im.height * 4,
                   "pixel count does not match the size");

  const int layerSide = baseDocument().highlight.layerSize;
  glint::Result<renderer::ImageRgbaF> sized = renderer::resizeImage(im, layerSide, layerSide);
  if (!sized) {
    GLINT_FUZZ_CHECK(!sized.problems().empty(), "a failed resize without a problem");
    return 0;
  }
  const renderer::ImageRgbaF& small = sized.value();
  GLINT_FUZZ_CHECK(small.width == layerSide && small.height == layerSide &&
                       small.pixels.size() == static_cast<std::size_t>(layerSide) * layerSide * 4,
                   "resized to " + std::to_string(small.width) + " x " +
                       std::to_string(small.height) + ", not the layer's size");
  checkWithinRange(im, small);
  glint::Result<renderer::ImageAtSize> at =
      renderer::readImageFromMemoryAt(bytes, layerSide, layerSide, limits);
  GLINT_FUZZ_CHECK(at.ok(), "read whole but not at the layer's size: " + at.error());
  GLINT_FUZZ_CHECK(at->fileWidth == im.width && at->fileHeight == im.height,
                   "reading at a size reported another file size");
  GLINT_FUZZ_CHECK(at->image.pixels.size() == small.pixels.size() &&
                       std::memcmp(at->image.pixels.data(), small.pixels.data(),
                                   small.pixels.size() * sizeof(float)) == 0,
                   "reading at the layer's size differs from reading whole and resizing");

  for (glint::LayerKind kind : {glint::LayerKind::Color, glint::LayerKind::Intensity}) {
    glint::Result<glint::SetLayerOp> op = glint::server::layerFromImage(small, 0, kind);
    GLINT_FUZZ_CHECK(op.ok(), "layerFromImage refused a decoded image: " + op.error());
    glint::Document doc = baseDocument();
    glint::Result<glint::AppliedOp> applied = glint::applyOp(doc, glint::Op(op.value()));
    if (!applied) continue;  // e.g. non-finite texels of an EXR: refused, as the route answers
    const auto problems = glint::validateDocument(doc);
    GLINT_FUZZ_CHECK(
        problems.empty(),
        "the document after the upload's set-layer does not validate:\n" + fuzz::show(problems));
  }
  return 0;
}
