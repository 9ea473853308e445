// libwebp encoding and decoding, PSNR, and the image helpers of image.h that need no library
// (sRGB tables, size checks, conversions). JPEG and PNG go through image_io.cpp (OpenImageIO),
// which keeps OpenImageIO's headers out of this file.
#include "glint/renderer/frame_encoder.h"

#include <webp/decode.h>
#include <webp/encode.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "glint/renderer/image.h"

namespace glint::renderer {

namespace {

// ---------------------------------------------------------------------------------------------
// sRGB.

double encodeSrgb(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

double decodeSrgb(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

// threshold[c]: the linear value at which round(255 * encode(x)) steps from c to c + 1, i.e.
// decode((c + 0.5) / 255) (the encoding is monotonic, so the code of x is the number of
// thresholds <= x). Buckets over [0, 1] in steps of 1/4096 give the lowest possible code of a
// bucket; a short scan up the thresholds finishes (at most 2 steps: the steepest slope of
// 255 * encode is 255 * 12.92 / 4096 < 1 code per bucket).
constexpr int kSrgbBuckets = 4096;

struct SrgbTables {
  std::array<float, 256> toLinear{};
  std::array<double, 255> threshold{};
  std::array<std::uint8_t, kSrgbBuckets + 1> bucketStart{};

  SrgbTables() {
    for (int c = 0; c < 256; ++c) toLinear[c] = static_cast<float>(decodeSrgb(c / 255.0));
    for (int c = 0; c < 255; ++c) threshold[c] = decodeSrgb((c + 0.5) / 255.0);
    for (int i = 0; i <= kSrgbBuckets; ++i) {
      const double x = static_cast<double>(i) / kSrgbBuckets;
      bucketStart[i] = static_cast<std::uint8_t>(
          std::upper_bound(threshold.begin(), threshold.end(), x) - threshold.begin());
    }
  }
};

const SrgbTables& srgbTables() {
  static const SrgbTables tables;
  return tables;
}

std::uint8_t encodeSrgb8(const SrgbTables& t, float linear) {
  if (!(linear > 0)) return 0;  // also NaN
  if (linear >= 1) return 255;
  const double x = linear;
  // x * 4096 is exact in double, so bucket / 4096 <= x and bucketStart is a lower bound.
  int c = t.bucketStart[static_cast<int>(x * kSrgbBuckets)];
  while (c < 255 && x >= t.threshold[c]) ++c;
  return static_cast<std::uint8_t>(c);
}

std::uint8_t unitToByte(float v) {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return static_cast<std::uint8_t>(std::lround(v * 255.0f));
}

// ---------------------------------------------------------------------------------------------
// Checks.

std::vector<Problem> checkOptions(const EncodeOptions& o) {
  std::vector<Problem> problems;
  if (!(o.quality >= 0 && o.quality <= 100))
    problems.push_back({"/quality", "must be between 0 and 100"});
  if (o.webpMethod < 0 || o.webpMethod > 6)
    problems.push_back({"/webpMethod", "must be between 0 and 6"});
  if (o.losslessLevel < 0 || o.losslessLevel > 9)
    problems.push_back({"/losslessLevel", "must be between 0 and 9"});
  switch (o.format) {
    case FrameFormat::WebpLossy:
    case FrameFormat::WebpLossless:
    case FrameFormat::Jpeg:
    case FrameFormat::Png:
      break;
    default:
      problems.push_back({"/format", "unknown frame format"});
  }
  return problems;
}

bool isOpaque(const ImageRgba8& image) {
  const std::uint8_t* p = image.pixels.data();
  const std::size_t n = image.pixels.size();
  std::uint8_t all = 255;
  for (std::size_t i = 3; i < n; i += 4) all &= p[i];
  return all == 255;
}

// ---------------------------------------------------------------------------------------------
// WebP.

const char* webpEncodingError(WebPEncodingError e) {
  switch (e) {
    case VP8_ENC_OK:
      return "no error";
    case VP8_ENC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case VP8_ENC_ERROR_BITSTREAM_OUT_OF_MEMORY:
      return "out of memory for the bitstream";
    case VP8_ENC_ERROR_NULL_PARAMETER:
      return "null parameter";
    case VP8_ENC_ERROR_INVALID_CONFIGURATION:
      return "invalid configuration";
    case VP8_ENC_ERROR_BAD_DIMENSION:
      return "bad dimension";
    case VP8_ENC_ERROR_PARTITION0_OVERFLOW:
      return "partition 0 overflow (try a lower quality)";
    case VP8_ENC_ERROR_PARTITION_OVERFLOW:
      return "partition overflow";
    case VP8_ENC_ERROR_BAD_WRITE:
      return "write failed";
    case VP8_ENC_ERROR_FILE_TOO_BIG:
      return "file too big";
    case VP8_ENC_ERROR_USER_ABORT:
      return "aborted";
    default:
      return "unknown error";
  }
}

const char* webpStatus(VP8StatusCode s) {
  switch (s) {
    case VP8_STATUS_OK:
      return "ok";
    case VP8_STATUS_OUT_OF_MEMORY:
      return "out of memory";
    case VP8_STATUS_INVALID_PARAM:
      return "invalid parameter";
    case VP8_STATUS_BITSTREAM_ERROR:
      return "corrupt bitstream";
    case VP8_STATUS_UNSUPPORTED_FEATURE:
      return "unsupported feature";
    case VP8_STATUS_SUSPENDED:
      return "suspended";
    case VP8_STATUS_USER_ABORT:
      return "aborted";
    case VP8_STATUS_NOT_ENOUGH_DATA:
      return "truncated data";
    default:
      return "unknown error";
  }
}

int appendToVector(const std::uint8_t* data, std::size_t size, const WebPPicture* picture) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(picture->custom_ptr);
  out->insert(out->end(), data, data + size);
  return 1;
}

Result<std::vector<std::uint8_t>> encodeWebp(const ImageRgba8& image, const EncodeOptions& o) {
  if (image.width > WEBP_MAX_DIMENSION)
    return Problem{"/width", "must be at most " + std::to_string(WEBP_MAX_DIMENSION) + " for WebP"};
  if (image.height > WEBP_MAX_DIMENSION)
    return Problem{"/height",
                   "must be at most " + std::to_string(WEBP_MAX_DIMENSION) + " for WebP"};

  const bool lossless = o.format == FrameFormat::WebpLossless;
  WebPConfig config;
  if (!WebPConfigInit(&config)) return Problem{"", "libwebp: version mismatch"};
  if (lossless) {
    if (!WebPConfigLosslessPreset(&config, o.losslessLevel))
      return Problem{"/losslessLevel", "must be between 0 and 9"};
    config.exact = 1;  // keep the RGB under transparent pixels: colour-exact means exact
  } else {
    config.quality = o.quality;
    config.method = o.webpMethod;
  }
  config.thread_level = 0;
  if (!WebPValidateConfig(&config)) return Problem{"", "libwebp: invalid configuration"};

  WebPPicture picture;
  if (!WebPPictureInit(&picture)) return Problem{"", "libwebp: version mismatch"};
  picture.width = image.width;
  picture.height = image.height;
  picture.use_argb = lossless ? 1 : 0;
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<std::size_t>(image.width) * image.height / (lossless ? 2 : 8) + 1024);
  picture.writer = appendToVector;
  picture.custom_ptr = &out;

  const int stride = image.width * 4;
  const bool imported = isOpaque(image)
                            ? WebPPictureImportRGBX(&picture, image.pixels.data(), stride) != 0
                            : WebPPictureImportRGBA(&picture, image.pixels.data(), stride) != 0;
  if (!imported) {
    WebPPictureFree(&picture);
    return Problem{"", "libwebp: cannot import the picture (out of memory)"};
  }
  const bool encoded = WebPEncode(&config, &picture) != 0;
  const WebPEncodingError error = picture.error_code;
  WebPPictureFree(&picture);
  if (!encoded) return Problem{"", std::string("libwebp: ") + webpEncodingError(error)};
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// image.h helpers.

float linearToSrgb(float linear) {
  if (!(linear > 0)) return 0;
  if (linear >= 1) return 1;
  return static_cast<float>(encodeSrgb(linear));
}

float srgbToLinear(float encoded) {
  if (!(encoded > 0)) return 0;
  if (encoded >= 1) return 1;
  return static_cast<float>(decodeSrgb(encoded));
}

std::uint8_t linearToSrgb8(float linear) {
  return encodeSrgb8(srgbTables(), linear);
}

float srgb8ToLinear(std::uint8_t code) {
  return srgbTables().toLinear[code];
}

std::vector<Problem> checkImage(int width, int height, std::size_t pixelCount) {
  std::vector<Problem> problems;
  if (width <= 0) problems.push_back({"/width", "must be > 0 (the image is empty)"});
  if (height <= 0) problems.push_back({"/height", "must be > 0 (the image is empty)"});
  if (problems.empty()) {
    const std::uint64_t expected = static_cast<std::uint64_t>(width) * height * 4;
    if (pixelCount != expected)
      problems.push_back({"/pixels", "has " + std::to_string(pixelCount) +
                                         " values, width * height * 4 is " +
                                         std::to_string(expected)});
  }
  return problems;
}

ImageRgba8 toSrgb8(const ImageRgbaF& image) {
  const SrgbTables& t = srgbTables();
  ImageRgba8 out;
  out.width = image.width;
  out.height = image.height;
  out.pixels.assign(image.pixels.size(), 0);
  const std::size_t n = image.pixels.size() / 4 * 4;
  for (std::size_t i = 0; i < n; i += 4) {
    out.pixels[i + 0] = encodeSrgb8(t, image.pixels[i + 0]);
    out.pixels[i + 1] = encodeSrgb8(t, image.pixels[i + 1]);
    out.pixels[i + 2] = encodeSrgb8(t, image.pixels[i + 2]);
    out.pixels[i + 3] = unitToByte(image.pixels[i + 3]);
  }
  return out;
}

ImageRgbaF toLinear(const ImageRgba8& image) {
  const SrgbTables& t = srgbTables();
  ImageRgbaF out;
  out.width = image.width;
  out.height = image.height;
  out.pixels.assign(image.pixels.size(), 0);
  const std::size_t n = image.pixels.size() / 4 * 4;
  for (std::size_t i = 0; i < n; i += 4) {
    out.pixels[i + 0] = t.toLinear[image.pixels[i + 0]];
    out.pixels[i + 1] = t.toLinear[image.pixels[i + 1]];
    out.pixels[i + 2] = t.toLinear[image.pixels[i + 2]];
    out.pixels[i + 3] = image.pixels[i + 3] / 255.0f;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// frame_encoder.h.

const char* frameFormatName(FrameFormat format) {
  switch (format) {
    case FrameFormat::WebpLossy:
      return "webp-lossy";
    case FrameFormat::WebpLossless:
      return "webp-lossless";
    case FrameFormat::Jpeg:
      return "jpeg";
    case FrameFormat::Png:
      return "png";
  }
  return "unknown";
}

Result<std::vector<std::uint8_t>> encodeFrame(const ImageRgba8& image,
                                              const EncodeOptions& options) {
  std::vector<Problem> problems = checkImage(image.width, image.height, image.pixels.size());
  std::vector<Problem> optionProblems = checkOptions(options);
  problems.insert(problems.end(), optionProblems.begin(), optionProblems.end());
  if (!problems.empty()) return problems;

  switch (options.format) {
    case FrameFormat::WebpLossy:
    case FrameFormat::WebpLossless:
      return encodeWebp(image, options);
    case FrameFormat::Jpeg: {
      WriteOptions w;
      w.jpegQuality = options.quality;
      return encodeImage(ImageFileType::Jpeg, image, w);
    }
    case FrameFormat::Png: {
      WriteOptions w;
      w.losslessLevel = options.losslessLevel;
      return encodeImage(ImageFileType::Png, image, w);
    }
  }
  return Problem{"/format", "unknown frame format"};
}

Result<ImageRgba8> decodeWebp(std::span<const std::uint8_t> bytes, const ReadLimits& limits) {
  WebPDecoderConfig config;
  if (!WebPInitDecoderConfig(&config)) return Problem{"", "libwebp: version mismatch"};
  const VP8StatusCode features = WebPGetFeatures(bytes.data(), bytes.size(), &config.input);
  if (features != VP8_STATUS_OK)
    return Problem{"", std::string("not a WebP image: ") + webpStatus(features)};
  if (config.input.has_animation) return Problem{"", "animated WebP is not supported"};
  const int w = config.input.width;
  const int h = config.input.height;
  if (w <= 0 || h <= 0) return Problem{"", "WebP image has no pixels"};
  if (w > limits.maxWidth || h > limits.maxHeight ||
      static_cast<std::int64_t>(w) * h > limits.maxPixels)
    return Problem{"", "WebP image is " + std::to_string(w) + " x " + std::to_string(h) +
                           ", larger than the limit of " + std::to_string(limits.maxWidth) + " x " +
                           std::to_string(limits.maxHeight) + " and " +
                           std::to_string(limits.maxPixels) + " pixels"};

  ImageRgba8 image;
  image.width = w;
  image.height = h;
  image.pixels.resize(static_cast<std::size_t>(w) * h * 4);
  config.output.colorspace = MODE_RGBA;
  config.output.is_external_memory = 1;
  config.output.u.RGBA.rgba = image.pixels.data();
  config.output.u.RGBA.stride = w * 4;
  config.output.u.RGBA.size = image.pixels.size();
  const VP8StatusCode status = WebPDecode(bytes.data(), bytes.size(), &config);
  WebPFreeDecBuffer(&config.output);
  if (status != VP8_STATUS_OK)
    return Problem{"", std::string("cannot decode WebP: ") + webpStatus(status)};
  return image;
}

double psnr(const ImageRgba8& a, const ImageRgba8& b) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (a.width != b.width || a.height != b.height) return nan;
  if (!checkImage(a.width, a.height, a.pixels.size()).empty()) return nan;
  if (!checkImage(b.width, b.height, b.pixels.size()).empty()) return nan;
  std::uint64_t sum = 0;
  const std::size_t n = a.pixels.size();
  for (std::size_t i = 0; i < n; i += 4) {
    for (std::size_t c = 0; c < 3; ++c) {
      const int d = int{a.pixels[i + c]} - int{b.pixels[i + c]};
      sum += static_cast<std::uint64_t>(d * d);
    }
  }
  if (sum == 0) return std::numeric_limits<double>::infinity();
  const double mse = static_cast<double>(sum) / (static_cast<double>(n / 4) * 3.0);
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace glint::renderer
