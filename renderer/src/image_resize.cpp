// Resizing: area averaging when shrinking (area_shrink.h), OpenImageIO's ImageBufAlgo::resize
// (bilinear) when growing. Kept apart from image_io.cpp (file I/O).
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>

#include "area_shrink.h"
#include "glint/renderer/image.h"

namespace glint::renderer {

namespace detail {

std::vector<AreaShrink::Tap> AreaShrink::tapsFor(int src, int dst) {
  std::vector<Tap> taps(static_cast<std::size_t>(src));
  for (int i = 0; i < src; ++i) {
    const std::int64_t start = std::int64_t{i} * dst;
    const auto first = static_cast<int>(start / src);
    const std::int64_t boundary = std::int64_t{first + 1} * src;
    taps[static_cast<std::size_t>(i)] = {first, std::min<std::int64_t>(dst, boundary - start)};
  }
  return taps;
}

AreaShrink::AreaShrink(int srcW, int srcH, int dstW, int dstH)
    : srcW_(srcW),
      srcH_(srcH),
      dstW_(dstW),
      dstH_(dstH),
      columns_(tapsFor(srcW, dstW)),
      rows_(tapsFor(srcH, dstH)),
      rowSums_(static_cast<std::size_t>(dstW) * 4),
      current_(static_cast<std::size_t>(dstW) * 4),
      next_(static_cast<std::size_t>(dstW) * 4),
      out_{dstW, dstH, std::vector<float>(static_cast<std::size_t>(dstW) * dstH * 4)} {}

void AreaShrink::addRow(const float* rgba) {
  if (sourceRow_ >= srcH_) return;
  std::fill(rowSums_.begin(), rowSums_.end(), 0.0);
  for (int i = 0; i < srcW_; ++i) {
    const Tap& t = columns_[static_cast<std::size_t>(i)];
    const float* p = rgba + static_cast<std::size_t>(i) * 4;
    double* into = &rowSums_[static_cast<std::size_t>(t.first) * 4];
    const auto w = static_cast<double>(t.weight);
    for (int c = 0; c < 4; ++c) into[c] += w * p[c];
    if (t.weight < dstW_) {
      const auto rest = static_cast<double>(dstW_ - t.weight);
      for (int c = 0; c < 4; ++c) into[4 + c] += rest * p[c];
    }
  }
  const Tap& t = rows_[static_cast<std::size_t>(sourceRow_++)];
  while (outRow_ < t.first) emitRow();
  const auto w = static_cast<double>(t.weight);
  for (std::size_t k = 0; k < rowSums_.size(); ++k) current_[k] += w * rowSums_[k];
  if (t.weight < dstH_) {
    const auto rest = static_cast<double>(dstH_ - t.weight);
    for (std::size_t k = 0; k < rowSums_.size(); ++k) next_[k] += rest * rowSums_[k];
  }
}

void AreaShrink::emitRow() {
  if (outRow_ >= dstH_) return;
  // Every output texel's weights add up to srcW * srcH (the units of area_shrink.h).
  const double area = static_cast<double>(srcW_) * srcH_;
  float* row = &out_.pixels[static_cast<std::size_t>(outRow_) * dstW_ * 4];
  for (std::size_t k = 0; k < current_.size(); ++k) row[k] = static_cast<float>(current_[k] / area);
  current_.swap(next_);
  std::fill(next_.begin(), next_.end(), 0.0);
  ++outRow_;
}

ImageRgbaF AreaShrink::finish() {
  while (outRow_ < dstH_) emitRow();
  return std::move(out_);
}

}  // namespace detail

Result<ImageRgbaF> resizeImage(const ImageRgbaF& image, int width, int height) {
  if (image.width < 1 || image.height < 1 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * 4)
    return Problem{"", "the image has no pixels"};
  if (width < 1 || height < 1) return Problem{"", "the target size must be at least 1x1"};
  if (width == image.width && height == image.height) return image;
  if (width <= image.width && height <= image.height) {
    detail::AreaShrink shrink(image.width, image.height, width, height);
    for (int y = 0; y < image.height; ++y)
      shrink.addRow(&image.pixels[static_cast<std::size_t>(y) * image.width * 4]);
    return shrink.finish();
  }
  const OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
  // The buffer wraps the caller's pixels (no copy); resize only reads it.
  const OIIO::ImageBuf source(spec, const_cast<float*>(image.pixels.data()));
  // Growing along at least one axis: bilinear (triangle), which never overshoots either (a
  // layer's values stay within the source's range); box along an axis that shrinks meanwhile.
  const bool shrinking = width * height < image.width * image.height;
  const OIIO::ROI roi(0, width, 0, height, 0, 1, 0, 4);
  OIIO::ImageBuf resized =
      OIIO::ImageBufAlgo::resize(source, shrinking ? "box" : "triangle", 0.0f, roi, 1);
  if (resized.has_error()) return Problem{"", "resizing failed: " + resized.geterror()};
  ImageRgbaF out{width, height, std::vector<float>(static_cast<std::size_t>(width) * height * 4)};
  if (!resized.get_pixels(roi, OIIO::TypeDesc::FLOAT, out.pixels.data()))
    return Problem{"", "resizing failed: " + resized.geterror()};
  return out;
}

}  // namespace glint::renderer
