// Resizing with OpenImageIO's ImageBufAlgo::resize, kept apart from image_io.cpp (file I/O).
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "glint/renderer/image.h"

namespace glint::renderer {

Result<ImageRgbaF> resizeImage(const ImageRgbaF& image, int width, int height) {
  if (image.width < 1 || image.height < 1 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * 4)
    return Problem{"", "the image has no pixels"};
  if (width < 1 || height < 1) return Problem{"", "the target size must be at least 1x1"};
  if (width == image.width && height == image.height) return image;
  const OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
  // The buffer wraps the caller's pixels (no copy); resize only reads it.
  const OIIO::ImageBuf source(spec, const_cast<float*>(image.pixels.data()));
  // Box when shrinking: the mean of the texels each one covers, which never rings (a layer's
  // values stay within the source's range); triangle (bilinear) when growing, likewise.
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
