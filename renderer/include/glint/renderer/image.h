// Plain images and the sRGB transfer function, plus image files in and out.
//
// ImageRgba8 is what the renderer reads back and what the encoders take: sRGB-encoded 8-bit RGBA
// with straight (not premultiplied) alpha. ImageRgbaF is linear light, for EXR files and float
// G-buffers. Both are row-major with row 0 at the top (a GL readback is bottom-up: flip it first).
//
// The file functions (image_io.cpp, OpenImageIO) choose the format by extension when writing and
// by the first bytes when reading (PNG, JPEG, WebP, OpenEXR). Reading checks the header against
// ReadLimits before allocating pixels, and returns a Problem for corrupt, truncated or foreign
// data. OpenImageIO's headers stay in image_io.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "glint/core/result.h"

namespace glint::renderer {

struct ImageRgba8 {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height * 4 bytes, row-major, row 0 = top, RGBA
};

struct ImageRgbaF {
  int width = 0;
  int height = 0;
  std::vector<float> pixels;  ///< width * height * 4 floats, linear RGB + straight alpha
};

// ---------------------------------------------------------------------------------------------
// sRGB (IEC 61966-2-1): encoded = 12.92 * linear for linear <= 0.0031308, else
// 1.055 * linear^(1/2.4) - 0.055; its inverse switches at encoded 0.04045.

/// The exact piecewise sRGB encoding of a linear value; clamps to [0, 1], NaN gives 0.
float linearToSrgb(float linear);
/// The exact piecewise sRGB decoding of an encoded value in [0, 1] (clamped; NaN gives 0).
float srgbToLinear(float encoded);
/// round(255 * linearToSrgb(linear)), computed exactly in double precision (a table of the 255
/// decision thresholds, so that it is also fast). Clamps; NaN gives 0.
std::uint8_t linearToSrgb8(float linear);
/// srgbToLinear(code / 255), from a table. linearToSrgb8(srgb8ToLinear(c)) == c for every code.
float srgb8ToLinear(std::uint8_t code);
/// RGB through linearToSrgb8, alpha as round(255 * clamp(a, 0, 1)). Same size.
ImageRgba8 toSrgb8(const ImageRgbaF& image);
/// RGB through srgb8ToLinear, alpha as a / 255. Same size.
ImageRgbaF toLinear(const ImageRgba8& image);

/// A problem when width or height is not positive or pixels.size() != width * height * 4
/// (pointers "/width", "/height", "/pixels"); otherwise an empty list.
std::vector<Problem> checkImage(int width, int height, std::size_t pixelCount);

// ---------------------------------------------------------------------------------------------
// Files (image_io.cpp).

enum class ImageFileType { Png, Jpeg, Webp, Exr };

/// "png", "jpeg", "webp", "exr".
std::string_view imageFileTypeName(ImageFileType type);
/// By extension, case-insensitive: .png, .jpg/.jpeg, .webp, .exr; nullopt for anything else.
std::optional<ImageFileType> imageFileTypeFromPath(std::string_view path);
/// By magic bytes (PNG signature, JPEG SOI, RIFF....WEBP, EXR 76 2f 31 01); nullopt otherwise.
std::optional<ImageFileType> sniffImageFileType(std::span<const std::uint8_t> bytes);

/// Refused before any pixel is allocated. The defaults suit `glint render` and uploads; a server
/// may pass tighter ones.
struct ReadLimits {
  int maxWidth = 8192;
  int maxHeight = 8192;
  std::int64_t maxPixels = std::int64_t{8192} * 8192;  ///< width * height
  int maxChannels = 16;                                ///< channels in the file (4 are kept)
};

struct WriteOptions {
  float jpegQuality = 90;  ///< 0..100, .jpg/.jpeg only
  int losslessLevel = 6;   ///< 0..9: zlib level of .png, lossless preset of .webp
  bool exrFloat = false;   ///< .exr: 32-bit float channels instead of half
};

/// Writes by extension: .png (8-bit, RGB when fully opaque), .jpg/.jpeg (8-bit RGB, alpha
/// dropped), .webp (lossless, colour-exact), .exr (linear half or float RGBA, zip). 8-bit input
/// is sRGB and is linearised for EXR; float input is linear and is sRGB-encoded for the 8-bit
/// formats. The file is written to a temporary name beside it and renamed, so a failed write
/// leaves no partial file. Returns the number of bytes written; errors name the file.
Result<std::size_t> writeImage(const std::string& path, const ImageRgba8& image,
                               const WriteOptions& options = {});
Result<std::size_t> writeImage(const std::string& path, const ImageRgbaF& image,
                               const WriteOptions& options = {});

/// Encodes to the bytes writeImage would write.
Result<std::vector<std::uint8_t>> encodeImage(ImageFileType type, const ImageRgba8& image,
                                              const WriteOptions& options = {});
Result<std::vector<std::uint8_t>> encodeImage(ImageFileType type, const ImageRgbaF& image,
                                              const WriteOptions& options = {});

/// Reads a PNG, JPEG, WebP or OpenEXR file (format by content, not by extension) into linear
/// float RGBA. Integer-coded files (8- or 16-bit PNG, JPEG, WebP) are taken as sRGB and decoded
/// exactly (8-bit codes match srgb8ToLinear); float files (EXR) stay as they are. Grey is
/// replicated to RGB; a missing alpha is 1. Only the first subimage and MIP level are read.
Result<ImageRgbaF> readImage(const std::string& path, const ReadLimits& limits = {});
/// `image` at width x height (image_resize.cpp): when it shrinks along both axes, each texel is
/// the exact mean of the source area it covers (partial texels by their covered fraction);
/// otherwise bilinear (OpenImageIO). No value leaves the source's range.
Result<ImageRgbaF> resizeImage(const ImageRgbaF& image, int width, int height);

/// readImage from bytes in memory (an upload); the bytes must outlive the call only.
Result<ImageRgbaF> readImageFromMemory(std::span<const std::uint8_t> bytes,
                                       const ReadLimits& limits = {});
/// readImageFromMemory, then resizeImage to width x height (the same texels, up to the order of
/// float additions), in one pass when it shrinks: the file is decoded a strip of rows at a time
/// and each row is area-averaged as it arrives, so its full size never exists in float (a
/// 4000 x 4000 photograph would be 256 MB of it). An upload becomes its layer's size this way,
/// before it becomes an op, is stored or sent. The limits apply to the file's own size.
/// `betweenStrips`, when given, runs before each strip (about 1 MiB of the file's samples): the
/// server's import waits there while frames are drawn.
struct ImageAtSize {
  ImageRgbaF image;   ///< at the size asked for
  int fileWidth = 0;  ///< the file's own size
  int fileHeight = 0;
};
Result<ImageAtSize> readImageFromMemoryAt(std::span<const std::uint8_t> bytes, int width,
                                          int height, const ReadLimits& limits = {},
                                          const std::function<void()>& betweenStrips = {});

}  // namespace glint::renderer
