// Image files through OpenImageIO (PNG, JPEG, OpenEXR) and libwebp (WebP, via frame_encoder.cpp).
// OpenImageIO's headers are heavy and stay in this translation unit.
//
// Reading: the format comes from the first bytes, never from the extension; the header is read
// and checked against ReadLimits before any pixel buffer exists; every OpenImageIO call is
// inside a try block and every failure is turned into a Problem that names the file (or
// "image data" for bytes in memory). WebP is decoded by libwebp directly (decodeWebp): its
// dimensions are checked from the bitstream header before the pixels are allocated, which
// OpenImageIO's WebP reader does not promise.
//
// Alpha: OpenImageIO associates (premultiplies) alpha on reading PNG and un-premultiplies on
// writing unless told otherwise; Glint's images carry straight alpha, so both directions ask
// for "oiio:UnassociatedAlpha". EXR is written and read as the numbers given (Glint's renders
// are opaque, where the two conventions agree).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <unistd.h>
#include <zlib.h>

#include "area_shrink.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/image.h"

namespace glint::renderer {

namespace {

constexpr std::uint8_t kPngMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::uint8_t kExrMagic[4] = {0x76, 0x2f, 0x31, 0x01};

// OpenImageIO's name of the plugin, so that the content (sniffed) and not a file name picks it.
const char* oiioFormat(ImageFileType type) {
  switch (type) {
    case ImageFileType::Png:
      return "png";
    case ImageFileType::Jpeg:
      return "jpeg";
    case ImageFileType::Webp:
      return "webp";
    case ImageFileType::Exr:
      return "openexr";
  }
  return "png";
}

// A file name for the writers and for memory, whose extension names the plugin.
const char* oiioName(ImageFileType type) {
  switch (type) {
    case ImageFileType::Png:
      return "glint.png";
    case ImageFileType::Jpeg:
      return "glint.jpg";
    case ImageFileType::Webp:
      return "glint.webp";
    case ImageFileType::Exr:
      return "glint.exr";
  }
  return "glint.png";
}

std::string quoted(const std::string& path) {
  return "'" + path + "'";
}

std::string lowerExtension(std::string_view path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) return "";
  std::string ext(path.substr(dot));
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Glues a library's error text to our context, on one line.
std::string withDetail(std::string what, std::string detail) {
  std::replace(detail.begin(), detail.end(), '\n', ' ');
  while (!detail.empty() && detail.back() == ' ') detail.pop_back();
  if (detail.empty()) return what;
  return what + ": " + detail;
}

// Prefixes each problem's message with a subject ("'out.png'", "image data").
std::vector<Problem> about(const std::string& subject, std::vector<Problem> problems) {
  for (Problem& p : problems) p.message = subject + ": " + p.message;
  return problems;
}

Result<ImageRgbaF> imageOf(Result<ImageAtSize> read) {
  if (!read) return read.problems();
  return std::move(read->image);
}

// ---------------------------------------------------------------------------------------------
// Writing.

Result<std::vector<std::uint8_t>> encodeOiio(ImageFileType type, int width, int height,
                                             int channels, OIIO::TypeDesc fileFormat,
                                             OIIO::TypeDesc dataFormat, const void* data,
                                             OIIO::stride_t xstride, const WriteOptions& options) {
  std::vector<unsigned char> bytes;
  try {
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(oiioName(type), &proxy);
    if (!out)
      return Problem{
          "", withDetail("OpenImageIO has no writer for " + std::string(imageFileTypeName(type)),
                         OIIO::geterror())};
    OIIO::ImageSpec spec(width, height, channels, fileFormat);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    switch (type) {
      case ImageFileType::Jpeg: {
        const int q = std::clamp(static_cast<int>(std::lround(options.jpegQuality)), 1, 100);
        spec.attribute("Compression", "jpeg:" + std::to_string(q));
        spec.attribute("oiio:ColorSpace", "sRGB");
        break;
      }
      case ImageFileType::Png:
        spec.attribute("png:compressionLevel", options.losslessLevel);
        spec.attribute("oiio:ColorSpace", "sRGB");
        break;
      case ImageFileType::Exr:
        spec.attribute("Compression", "zip");
        spec.attribute("oiio:ColorSpace", "Linear");
        break;
      case ImageFileType::Webp:
        break;  // not here: libwebp
    }
    if (!out->open(oiioName(type), spec))
      return Problem{
          "", withDetail("cannot start the " + std::string(imageFileTypeName(type)) + " encoder",
                         out->geterror())};
    const bool written = out->write_image(dataFormat, data, xstride);
    const bool closed = out->close();
    if (!written || !closed)
      return Problem{
          "", withDetail("cannot encode " + std::string(imageFileTypeName(type)), out->geterror())};
  } catch (const std::exception& e) {
    return Problem{"",
                   withDetail("cannot encode " + std::string(imageFileTypeName(type)), e.what())};
  }
  return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

bool isOpaque(const ImageRgba8& image) {
  std::uint8_t all = 255;
  for (std::size_t i = 3; i < image.pixels.size(); i += 4) all &= image.pixels[i];
  return all == 255;
}

std::vector<Problem> checkWriteOptions(const WriteOptions& o) {
  std::vector<Problem> problems;
  if (!(o.jpegQuality >= 0 && o.jpegQuality <= 100))
    problems.push_back({"/jpegQuality", "must be between 0 and 100"});
  if (o.losslessLevel < 0 || o.losslessLevel > 9)
    problems.push_back({"/losslessLevel", "must be between 0 and 9"});
  return problems;
}

std::atomic<unsigned> gTempCounter{0};

// Writes to "<path>.tmp-<pid>-<n>" and renames over path.
Result<std::size_t> writeFileAtomically(const std::string& path,
                                        const std::vector<std::uint8_t>& bytes) {
  const std::string temp =
      path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(gTempCounter.fetch_add(1));
  std::FILE* f = std::fopen(temp.c_str(), "wb");
  if (!f) return Problem{"", "cannot write " + quoted(path) + ": " + std::strerror(errno)};
  const std::size_t put = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  const int writeErrno = errno;
  const bool flushed = std::fflush(f) == 0;
  const int flushErrno = errno;
  const bool closed = std::fclose(f) == 0;
  if (put != bytes.size() || !flushed || !closed) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    const int e = put != bytes.size() ? writeErrno : flushErrno;
    return Problem{"", "cannot write " + quoted(path) + ": " + std::strerror(e ? e : EIO)};
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    return Problem{"", "cannot write " + quoted(path) + ": " + ec.message()};
  }
  return bytes.size();
}

Result<ImageFileType> typeForWriting(const std::string& path) {
  const std::optional<ImageFileType> type = imageFileTypeFromPath(path);
  if (!type)
    return Problem{"", "cannot write " + quoted(path) + ": unsupported extension '" +
                           lowerExtension(path) + "' (use .png, .webp, .jpg, .jpeg or .exr)"};
  return *type;
}

template <typename Image>
Result<std::size_t> writeAny(const std::string& path, const Image& image,
                             const WriteOptions& options) {
  Result<ImageFileType> type = typeForWriting(path);
  if (!type) return type.problems();
  Result<std::vector<std::uint8_t>> bytes = encodeImage(type.value(), image, options);
  if (!bytes) return about("cannot write " + quoted(path), bytes.problems());
  return writeFileAtomically(path, bytes.value());
}

// ---------------------------------------------------------------------------------------------
// Reading.

bool isLinearColorSpace(const std::string& name) {
  std::string n = name;
  for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return n == "linear" || n == "scene_linear" || n == "lin_srgb" || n == "lin_rec709" ||
         n.rfind("linear", 0) == 0;
}

std::string limitText(const ReadLimits& limits) {
  return std::to_string(limits.maxWidth) + " x " + std::to_string(limits.maxHeight) + " and " +
         std::to_string(limits.maxPixels) + " pixels";
}

std::optional<Problem> sizeProblem(const std::string& subject, std::int64_t w, std::int64_t h,
                                   const ReadLimits& limits) {
  if (w <= limits.maxWidth && h <= limits.maxHeight && w * h <= limits.maxPixels)
    return std::nullopt;
  return Problem{"", subject + ": image is " + std::to_string(w) + " x " + std::to_string(h) +
                         ", larger than the limit of " + limitText(limits)};
}

// Maps the first channels (up to 4) of a decoded buffer to RGBA. In place (src == dst) only when
// the channels are already R, G, B (and A): each pixel then reads only itself.
template <typename T, typename ToLinear, typename ToAlpha>
void toRgba(const T* src, int srcChannels, int alpha, std::size_t count, float* dst,
            ToLinear linear, ToAlpha unit) {
  // Colour channels: the first three that are not alpha, or one grey channel.
  int colour[3] = {0, 0, 0};
  int found = 0;
  for (int c = 0; c < srcChannels && found < 3; ++c)
    if (c != alpha) colour[found++] = c;
  if (found < 3) colour[1] = colour[2] = colour[0];
  for (std::size_t i = 0; i < count; ++i) {
    const T* p = src + i * static_cast<std::size_t>(srcChannels);
    float* q = dst + i * 4;
    q[0] = linear(p[colour[0]]);
    q[1] = linear(p[colour[1]]);
    q[2] = linear(p[colour[2]]);
    q[3] = alpha >= 0 ? unit(p[alpha]) : 1.0f;
  }
}

// The reader's error text. Then closes it and drops whatever the close added (libjpeg warns
// again while finishing a truncated file): an error left pending when an ImageInput is destroyed
// leaks its string inside OpenImageIO 2.4.
std::string takeError(OIIO::ImageInput& in) {
  std::string error = in.geterror();
  in.close();
  (void)in.geterror();
  return error;
}

// OpenImageIO 2.4's IOMemReader checks where a read ends, not where it starts: an OpenEXR line
// offset table that points before the file (a negative seek) made it copy from before the
// buffer (fuzz_image found it; ASan: heap-buffer-overflow in IOMemReader::pread). A read that
// starts outside the bytes reads nothing, which the decoder reports as damage.
class BoundedMemReader final : public OIIO::Filesystem::IOMemReader {
 public:
  using IOMemReader::IOMemReader;
  std::size_t read(void* buf, std::size_t size) override {
    const std::size_t n = pread(buf, size, m_pos);
    m_pos += static_cast<std::int64_t>(n);
    return n;
  }
  std::size_t pread(void* buf, std::size_t size, std::int64_t offset) override {
    const auto total = static_cast<std::size_t>(m_buf.size());
    if (offset < 0 || static_cast<std::size_t>(offset) >= total) return 0;
    size = std::min(size, total - static_cast<std::size_t>(offset));
    if (size > 0) std::memcpy(buf, m_buf.data() + offset, size);
    return size;
  }
};

// Where decoded rows go, top to bottom: straight into a full-size image, or (`shrinkTo`) through
// an AreaShrink, so that the file's full size never exists in float.
class RowTarget {
 public:
  RowTarget(int width, int height, std::optional<std::pair<int, int>> shrinkTo) : width_(width) {
    if (shrinkTo) {
      shrink_.emplace(width, height, shrinkTo->first, shrinkTo->second);
      scratch_.resize(static_cast<std::size_t>(width) * 4);
    } else {
      image_ = ImageRgbaF{width, height,
                          std::vector<float>(static_cast<std::size_t>(width) * height * 4)};
    }
  }
  /// Where row y's width RGBA texels are to be written.
  float* row(int y) {
    return shrink_ ? scratch_.data() : &image_.pixels[static_cast<std::size_t>(y) * width_ * 4];
  }
  /// Row y is written.
  void done() {
    if (shrink_) shrink_->addRow(scratch_.data());
  }
  ImageRgbaF finish() { return shrink_ ? shrink_->finish() : std::move(image_); }

 private:
  int width_;
  std::optional<detail::AreaShrink> shrink_;
  std::vector<float> scratch_;
  ImageRgbaF image_;
};

// A shrink target when the size asked for is no larger than the file's along both axes.
std::optional<std::pair<int, int>> shrinkTarget(int width, int height,
                                                std::optional<std::pair<int, int>> size) {
  if (size && size->first >= 1 && size->second >= 1 && size->first <= width &&
      size->second <= height)
    return size;
  return std::nullopt;
}

// Opens with the given plugin (and proxy, for memory), checks the header, reads subimage 0 a
// strip of rows at a time (about 1 MiB of the file's samples; a tiled file in one piece), each
// row converted to linear RGBA as it arrives. With `shrinkTo` (no larger than the file along
// either axis) the rows are area-averaged to that size on the way (area_shrink.h).
Result<ImageAtSize> readOiio(ImageFileType type, const std::string& openName,
                             OIIO::Filesystem::IOProxy* proxy, const std::string& subject,
                             const ReadLimits& limits,
                             std::optional<std::pair<int, int>> shrinkTo = std::nullopt,
                             const std::function<void()>& betweenStrips = {}) {
  const std::string kind(imageFileTypeName(type));
  try {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    if (proxy) {
      void* ptr = proxy;
      config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &ptr);
    }
    std::unique_ptr<OIIO::ImageInput> in =
        OIIO::ImageInput::create(oiioFormat(type), false, &config, proxy);
    if (!in)
      return Problem{
          "", withDetail(subject + ": OpenImageIO has no reader for " + kind, OIIO::geterror())};
    OIIO::ImageSpec spec;
    if (!in->open(openName, spec, config))
      return Problem{"",
                     withDetail(subject + ": not a readable " + kind + " image", takeError(*in))};

    const int w = spec.width;
    const int h = spec.height;
    if (w <= 0 || h <= 0 || spec.depth != 1)
      return Problem{"", subject + ": " + kind + " header has no 2D pixels (" + std::to_string(w) +
                             " x " + std::to_string(h) + " x " + std::to_string(spec.depth) + ")"};
    if (std::optional<Problem> big = sizeProblem(subject, w, h, limits)) return *big;
    if (spec.nchannels <= 0 || spec.nchannels > limits.maxChannels)
      return Problem{"", subject + ": image has " + std::to_string(spec.nchannels) +
                             " channels (at most " + std::to_string(limits.maxChannels) +
                             " are accepted)"};
    if (spec.tile_width > limits.maxWidth || spec.tile_height > limits.maxHeight ||
        spec.tile_depth > 1)
      return Problem{"", subject + ": image tiles are larger than the image limit"};

    const int channels = std::min(spec.nchannels, 4);
    int alpha = spec.alpha_channel >= 0 && spec.alpha_channel < channels ? spec.alpha_channel : -1;
    if (alpha < 0 && channels == 2) alpha = 1;  // grey + alpha
    const bool integer = !spec.format.is_floating_point();
    const bool srgb = integer && !isLinearColorSpace(spec.get_string_attribute("oiio:ColorSpace"));
    // 8-bit files are read as 8-bit (their codes go through the exact srgb8ToLinear table);
    // everything else as float in [0, 1] (integers) or as stored (float files).
    const bool bytes = spec.format == OIIO::TypeDesc::UINT8;
    const OIIO::TypeDesc readAs = bytes ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
    const std::size_t rowSamples = static_cast<std::size_t>(w) * channels;
    const std::size_t sampleBytes = bytes ? 1 : sizeof(float);
    const bool tiled = spec.tile_width > 0;
    const int stripRows = tiled ? h
                                : static_cast<int>(std::clamp<std::size_t>(
                                      (std::size_t{1} << 20) / (rowSamples * sampleBytes), 1,
                                      static_cast<std::size_t>(h)));
    std::vector<std::uint8_t> strip(static_cast<std::size_t>(stripRows) * rowSamples * sampleBytes);

    RowTarget target(w, h, shrinkTarget(w, h, shrinkTo));
    for (int y0 = 0; y0 < h; y0 += stripRows) {
      if (betweenStrips) betweenStrips();
      const int y1 = std::min(h, y0 + stripRows);
      // A truncated JPEG decodes with a warning ("Premature end of JPEG file") and grey rows;
      // OpenImageIO records the warning as an error but reports success: take it as failure.
      const bool read =
          tiled ? in->read_image(0, 0, 0, channels, readAs, strip.data())
                : in->read_scanlines(0, 0, y0, y1, 0, 0, channels, readAs, strip.data());
      if (!read || in->has_error())
        return Problem{
            "", withDetail(subject + ": corrupt or truncated " + kind + " data", takeError(*in))};
      for (int y = y0; y < y1; ++y) {
        const std::size_t at = static_cast<std::size_t>(y - y0) * rowSamples;
        if (bytes) {
          const std::uint8_t* src = strip.data() + at;
          auto unit = [](std::uint8_t v) { return v / 255.0f; };
          if (srgb)
            toRgba(src, channels, alpha, w, target.row(y), srgb8ToLinear, unit);
          else
            toRgba(src, channels, alpha, w, target.row(y), unit, unit);
        } else {
          const float* src = reinterpret_cast<const float*>(strip.data()) + at;
          auto same = [](float v) { return v; };
          if (srgb)
            toRgba(src, channels, alpha, w, target.row(y), srgbToLinear, same);
          else
            toRgba(src, channels, alpha, w, target.row(y), same, same);
        }
        target.done();
      }
    }
    if (!in->close() || in->has_error())
      return Problem{"", withDetail(subject + ": corrupt " + kind + " data", takeError(*in))};
    return ImageAtSize{target.finish(), w, h};
  } catch (const std::exception& e) {
    return Problem{"", withDetail(subject + ": cannot read " + kind + " data", e.what())};
  }
}

Result<ImageAtSize> readWebp(std::span<const std::uint8_t> bytes, const std::string& subject,
                             const ReadLimits& limits, std::optional<std::pair<int, int>> shrinkTo,
                             const std::function<void()>& betweenStrips) {
  Result<ImageRgba8> decoded = decodeWebp(bytes, limits);
  if (!decoded) return about(subject, decoded.problems());
  const ImageRgba8& image = decoded.value();
  RowTarget target(image.width, image.height, shrinkTarget(image.width, image.height, shrinkTo));
  auto unit = [](std::uint8_t v) { return v / 255.0f; };
  for (int y = 0; y < image.height; ++y) {
    if (betweenStrips && y % 64 == 0) betweenStrips();
    toRgba(&image.pixels[static_cast<std::size_t>(y) * image.width * 4], 4, 3,
           static_cast<std::size_t>(image.width), target.row(y), srgb8ToLinear, unit);
    target.done();
  }
  return ImageAtSize{target.finish(), image.width, image.height};
}

std::uint32_t bigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

// Walks a PNG's chunks before libpng sees them: each complete, its CRC right, IHDR first, IEND
// reached. libpng reports such damage by longjmp through OpenImageIO's C++ frames, which leaks
// a string each time inside OpenImageIO 2.4 and prints "libpng error" to stderr; found here, it
// is only a Problem. (Damage inside the compressed IDAT stream under a valid CRC, which only a
// forged file has, still reaches libpng: it fails cleanly, leaking those few bytes.)
std::optional<std::string> pngStructureError(std::span<const std::uint8_t> b) {
  std::size_t at = 8;  // after the signature
  for (bool first = true;; first = false) {
    if (b.size() - at < 12) return "truncated PNG (it ends before its IEND chunk)";
    const std::uint32_t length = bigEndian32(&b[at]);
    if (length > 0x7fffffffu) return "corrupt PNG: a chunk length is out of range";
    const std::uint8_t* type = &b[at + 4];
    for (int i = 0; i < 4; ++i)
      if (!std::isalpha(type[i])) return "corrupt PNG: invalid chunk type";
    const std::string name(reinterpret_cast<const char*>(type), 4);
    if (first && (name != "IHDR" || length != 13))
      return "corrupt PNG: the first chunk is not a 13-byte IHDR";
    if (b.size() - at - 12 < length) return "truncated PNG (it ends inside a " + name + " chunk)";
    const auto crc = static_cast<std::uint32_t>(crc32_z(0, type, std::size_t{length} + 4));
    if (crc != bigEndian32(type + 4 + length))
      return "corrupt PNG: CRC mismatch in a " + name + " chunk";
    at += std::size_t{length} + 12;
    if (name == "IEND") return std::nullopt;
  }
}

std::uint32_t littleEndian32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
         std::uint32_t{p[3]} << 24;
}

// The bytes OpenEXR 3.1 reads for an attribute value of a type whose reader takes a fixed length
// whatever the declared size says; nullopt for the types read by their declared size (string,
// unknown ones, and floatvector and idmanifest when their sizes are whole) or by their content
// (chlist, preview, stringvector).
std::optional<std::size_t> fixedExrValueSize(std::string_view type) {
  static constexpr std::pair<std::string_view, std::size_t> kFixed[] = {
      {"box2i", 16},      {"box2f", 16},   {"chromaticities", 32},
      {"compression", 1}, {"double", 8},   {"envmap", 1},
      {"float", 4},       {"int", 4},      {"keycode", 28},
      {"lineOrder", 1},   {"m33f", 36},    {"m33d", 72},
      {"m44f", 64},       {"m44d", 128},   {"rational", 8},
      {"tiledesc", 9},    {"timecode", 8}, {"v2i", 8},
      {"v2f", 8},         {"v2d", 16},     {"v3i", 12},
      {"v3f", 12},        {"v3d", 24},     {"deepImageState", 1}};
  for (const auto& [name, size] : kFixed)
    if (name == type) return size;
  return std::nullopt;
}

// Why OpenEXR would read a different number of bytes than `value` holds for an attribute of this
// type, or what in it would make OpenEXR allocate more than the data holds; nullopt when neither.
std::optional<std::string> exrValueError(std::string_view type, std::span<const std::uint8_t> v) {
  if (const std::optional<std::size_t> fixed = fixedExrValueSize(type))
    return v.size() == *fixed ? std::nullopt
                              : std::optional<std::string>("holds " + std::to_string(v.size()) +
                                                           " bytes, not " + std::to_string(*fixed));
  if (type == "chlist") {  // channels (name, 16 bytes) up to an empty name, which ends the value
    std::size_t at = 0;
    while (at < v.size() && v[at] != 0) {
      const std::size_t end = std::min(v.size(), at + 256);
      std::size_t zero = at;
      while (zero < end && v[zero] != 0) ++zero;
      if (zero == end) return "has a channel name that is not terminated";
      at = zero + 1 + 16;
    }
    if (at + 1 != v.size()) return "has channels that do not end where its size says";
    return std::nullopt;
  }
  if (type == "preview") {  // width, height, then width x height RGBA bytes
    if (v.size() < 8) return "is shorter than a preview's size";
    const std::uint64_t pixels = std::uint64_t{littleEndian32(&v[0])} * littleEndian32(&v[4]);
    if (pixels > (v.size() - 8) / 4 || 8 + 4 * pixels != v.size())
      return "holds a preview whose pixels do not fill its size";
    return std::nullopt;
  }
  if (type == "floatvector" && v.size() % 4 != 0) return "holds a part of a float";
  if (type == "idmanifest" && v.size() < 4) return "is shorter than a manifest's size field";
  if (type == "stringvector") {  // strings, each a 32-bit length and its bytes
    for (std::size_t at = 0; at < v.size();) {
      if (v.size() - at < 4) return "has a string length cut short";
      const std::uint32_t length = littleEndian32(&v[at]);
      at += 4;
      if (length > v.size() - at) return "has a string longer than the attribute";
      at += length;
    }
  }
  return std::nullopt;
}

// Walks an OpenEXR header (every part's, for a multi-part file) before OpenEXR sees it, reading
// each attribute as OpenEXR 3.1 will: a name, a type, a 32-bit size and a value. No size may claim
// more bytes than the data holds, and a value must be read by OpenEXR's reader of its type to
// exactly its size: OpenEXR allocates a string's or an unknown type's declared size before
// reading it (a 70-byte upload claiming 2 GB took 2 GB), and a value it reads to another length
// (a channel list with a wrong size) puts it out of step with the sizes, so that it takes bytes of
// a value for the next attribute's size (a 1.3 KB upload then took 1.9 GB). Data windows (and a
// multi-part file's chunk counts, which size its offset tables) must be within the limits. Found
// by tests/fuzz/fuzz_image.
std::optional<std::string> exrHeaderError(std::span<const std::uint8_t> b,
                                          const ReadLimits& limits) {
  if (b.size() < 8) return "truncated OpenEXR (it ends before its header)";
  const bool multipart = (b[5] & 0x10) != 0;  // version field, bit 12
  std::size_t at = 8;
  auto skipString = [&](const char* what) -> std::optional<std::string> {
    const std::size_t end = std::min(b.size(), at + 256);
    for (std::size_t i = at; i < end; ++i)
      if (b[i] == 0) {
        at = i + 1;
        return std::nullopt;
      }
    return std::string("corrupt OpenEXR: an attribute ") + what + " is not terminated";
  };
  for (int part = 0; part < 10000; ++part) {
    for (;;) {  // one header: attributes up to an empty name
      if (at >= b.size()) return "truncated OpenEXR (it ends inside its header)";
      if (b[at] == 0) {
        ++at;
        break;
      }
      const std::size_t nameAt = at;
      if (auto e = skipString("name")) return e;
      const std::string name(reinterpret_cast<const char*>(&b[nameAt]), at - nameAt - 1);
      const std::size_t typeAt = at;
      if (auto e = skipString("type")) return e;
      const std::string type(reinterpret_cast<const char*>(&b[typeAt]), at - typeAt - 1);
      if (b.size() - at < 4) return "truncated OpenEXR (it ends inside attribute '" + name + "')";
      const std::uint32_t size = littleEndian32(&b[at]);
      at += 4;
      if (size > 0x7fffffffu || size > b.size() - at)
        return "corrupt OpenEXR: attribute '" + name + "' claims " + std::to_string(size) +
               " bytes, more than the data holds";
      const std::span<const std::uint8_t> value = b.subspan(at, size);
      if (const std::optional<std::string> e = exrValueError(type, value))
        return "corrupt OpenEXR: attribute '" + name + "' of type " + type + " " + *e;
      if (name == "dataWindow" && type == "box2i") {
        const auto coordinate = [&](int i) {
          return static_cast<std::int64_t>(
              static_cast<std::int32_t>(littleEndian32(&value[4 * i])));
        };
        const std::int64_t w = coordinate(2) - coordinate(0) + 1,
                           h = coordinate(3) - coordinate(1) + 1;
        if (w > limits.maxWidth || h > limits.maxHeight ||
            (w > 0 && h > 0 && w * h > limits.maxPixels))
          return "OpenEXR data window is " + std::to_string(w) + " x " + std::to_string(h) +
                 ", larger than the limit of " + limitText(limits);
      }
      if (name == "chunkCount" && type == "int" &&
          static_cast<std::int64_t>(littleEndian32(value.data())) > limits.maxPixels)
        return "corrupt OpenEXR: " + std::to_string(littleEndian32(value.data())) +
               " chunks, more than the limit's pixels";
      at += size;
    }
    // A multi-part file lists headers up to an empty one.
    if (!multipart || (at < b.size() && b[at] == 0)) return std::nullopt;
  }
  return "corrupt OpenEXR: too many parts";
}

// Reads a whole (small) file; used for WebP and for sniffing.
Result<std::vector<std::uint8_t>> readFileBytes(const std::string& path, std::size_t maxBytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Problem{"", "cannot read " + quoted(path) + ": " + std::strerror(errno)};
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[65536];
  for (;;) {
    const std::size_t want = std::min(sizeof chunk, maxBytes - bytes.size());
    if (want == 0) break;
    const std::size_t got = std::fread(chunk, 1, want, f);
    bytes.insert(bytes.end(), chunk, chunk + got);
    if (got < want) break;
  }
  const bool failed = std::ferror(f) != 0;
  const int e = errno;
  std::fclose(f);
  if (failed) return Problem{"", "cannot read " + quoted(path) + ": " + std::strerror(e)};
  return bytes;
}

Result<ImageAtSize> readBytes(ImageFileType type, std::span<const std::uint8_t> bytes,
                              const std::string& subject, const ReadLimits& limits,
                              std::optional<std::pair<int, int>> shrinkTo = std::nullopt,
                              const std::function<void()>& betweenStrips = {}) {
  if (type == ImageFileType::Webp) return readWebp(bytes, subject, limits, shrinkTo, betweenStrips);
  if (type == ImageFileType::Png) {
    if (const std::optional<std::string> error = pngStructureError(bytes))
      return Problem{"", subject + ": " + *error};
    // IHDR (checked above): width and height at bytes 16 and 20. libpng would refuse some
    // forged sizes itself, printing to stderr; these limits are tighter anyway.
    if (std::optional<Problem> big =
            sizeProblem(subject, bigEndian32(&bytes[16]), bigEndian32(&bytes[20]), limits))
      return *big;
  }
  if (type == ImageFileType::Exr)
    if (const std::optional<std::string> error = exrHeaderError(bytes, limits))
      return Problem{"", subject + ": " + *error};
  BoundedMemReader proxy(bytes.data(), bytes.size());
  return readOiio(type, oiioName(type), &proxy, subject, limits, shrinkTo, betweenStrips);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Types.

std::string_view imageFileTypeName(ImageFileType type) {
  switch (type) {
    case ImageFileType::Png:
      return "png";
    case ImageFileType::Jpeg:
      return "jpeg";
    case ImageFileType::Webp:
      return "webp";
    case ImageFileType::Exr:
      return "exr";
  }
  return "unknown";
}

std::optional<ImageFileType> imageFileTypeFromPath(std::string_view path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".png") return ImageFileType::Png;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFileType::Jpeg;
  if (ext == ".webp") return ImageFileType::Webp;
  if (ext == ".exr") return ImageFileType::Exr;
  return std::nullopt;
}

std::optional<ImageFileType> sniffImageFileType(std::span<const std::uint8_t> b) {
  if (b.size() >= 8 && std::memcmp(b.data(), kPngMagic, 8) == 0) return ImageFileType::Png;
  if (b.size() >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff) return ImageFileType::Jpeg;
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 &&
      std::memcmp(b.data() + 8, "WEBP", 4) == 0)
    return ImageFileType::Webp;
  if (b.size() >= 4 && std::memcmp(b.data(), kExrMagic, 4) == 0) return ImageFileType::Exr;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Encoding and writing.

Result<std::vector<std::uint8_t>> encodeImage(ImageFileType type, const ImageRgba8& image,
                                              const WriteOptions& options) {
  std::vector<Problem> problems = checkImage(image.width, image.height, image.pixels.size());
  std::vector<Problem> optionProblems = checkWriteOptions(options);
  problems.insert(problems.end(), optionProblems.begin(), optionProblems.end());
  if (!problems.empty()) return problems;
  if ((type == ImageFileType::Png || type == ImageFileType::Jpeg) &&
      (image.width > 65535 || image.height > 65535))
    return Problem{image.width > 65535 ? "/width" : "/height",
                   "must be at most 65535 for " + std::string(imageFileTypeName(type))};

  const auto xstride = static_cast<OIIO::stride_t>(4);
  switch (type) {
    case ImageFileType::Webp: {
      EncodeOptions o;
      o.format = FrameFormat::WebpLossless;
      o.losslessLevel = options.losslessLevel;
      return encodeFrame(image, o);
    }
    case ImageFileType::Jpeg:
      return encodeOiio(type, image.width, image.height, 3, OIIO::TypeDesc::UINT8,
                        OIIO::TypeDesc::UINT8, image.pixels.data(), xstride, options);
    case ImageFileType::Png:
      return encodeOiio(type, image.width, image.height, isOpaque(image) ? 3 : 4,
                        OIIO::TypeDesc::UINT8, OIIO::TypeDesc::UINT8, image.pixels.data(), xstride,
                        options);
    case ImageFileType::Exr:
      return encodeImage(type, toLinear(image), options);
  }
  return Problem{"", "unknown image file type"};
}

Result<std::vector<std::uint8_t>> encodeImage(ImageFileType type, const ImageRgbaF& image,
                                              const WriteOptions& options) {
  std::vector<Problem> problems = checkImage(image.width, image.height, image.pixels.size());
  std::vector<Problem> optionProblems = checkWriteOptions(options);
  problems.insert(problems.end(), optionProblems.begin(), optionProblems.end());
  if (!problems.empty()) return problems;
  if (type != ImageFileType::Exr) return encodeImage(type, toSrgb8(image), options);
  return encodeOiio(type, image.width, image.height, 4,
                    options.exrFloat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF,
                    OIIO::TypeDesc::FLOAT, image.pixels.data(), OIIO::AutoStride, options);
}

Result<std::size_t> writeImage(const std::string& path, const ImageRgba8& image,
                               const WriteOptions& options) {
  return writeAny(path, image, options);
}

Result<std::size_t> writeImage(const std::string& path, const ImageRgbaF& image,
                               const WriteOptions& options) {
  return writeAny(path, image, options);
}

// ---------------------------------------------------------------------------------------------
// Reading.

Result<ImageRgbaF> readImage(const std::string& path, const ReadLimits& limits) {
  const std::string subject = quoted(path);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    return Problem{"", "cannot read " + subject + ": is a directory"};
  Result<std::vector<std::uint8_t>> head = readFileBytes(path, 16);
  if (!head) return head.problems();
  const std::optional<ImageFileType> type = sniffImageFileType(head.value());
  if (!type)
    return Problem{"", subject + ": not a PNG, JPEG, WebP or OpenEXR file" +
                           std::string(head->empty() ? " (it is empty)" : "")};
  if (*type == ImageFileType::Jpeg || *type == ImageFileType::Exr)
    return imageOf(readOiio(*type, path, nullptr, subject, limits));
  // WebP and PNG are checked as a whole first (decodeWebp, pngStructureError): read into memory.
  // A RIFF size is 32 bits, so no WebP is larger than 4 GiB + 8 bytes; the same bound serves PNG.
  Result<std::vector<std::uint8_t>> bytes = readFileBytes(path, std::size_t{0xffffffffu} + 9);
  if (!bytes) return bytes.problems();
  return imageOf(readBytes(*type, bytes.value(), subject, limits));
}

Result<ImageRgbaF> readImageFromMemory(std::span<const std::uint8_t> bytes,
                                       const ReadLimits& limits) {
  const std::string subject = "image data";
  const std::optional<ImageFileType> type = sniffImageFileType(bytes);
  if (!type)
    return Problem{"", subject + ": not a PNG, JPEG, WebP or OpenEXR image" +
                           std::string(bytes.empty() ? " (no bytes)" : "")};
  return imageOf(readBytes(*type, bytes, subject, limits));
}

Result<ImageAtSize> readImageFromMemoryAt(std::span<const std::uint8_t> bytes, int width,
                                          int height, const ReadLimits& limits,
                                          const std::function<void()>& betweenStrips) {
  if (width < 1 || height < 1) return Problem{"", "the target size must be at least 1x1"};
  const std::string subject = "image data";
  const std::optional<ImageFileType> type = sniffImageFileType(bytes);
  if (!type)
    return Problem{"", subject + ": not a PNG, JPEG, WebP or OpenEXR image" +
                           std::string(bytes.empty() ? " (no bytes)" : "")};
  Result<ImageAtSize> read =
      readBytes(*type, bytes, subject, limits, std::pair{width, height}, betweenStrips);
  if (!read || (read->image.width == width && read->image.height == height)) return read;
  // Smaller than asked along some axis: read at the file's size (above), grown here.
  Result<ImageRgbaF> grown = resizeImage(read->image, width, height);
  if (!grown) return grown.problems();
  read->image = std::move(grown.value());
  return read;
}

}  // namespace glint::renderer
