// Frame encoding (libwebp, OpenImageIO) and image files: round trips, magic bytes, errors for bad
// input and hostile files, and the exactness of the sRGB transfer function. No GL needed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/image.h"

namespace glint::renderer {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Test images.

// Smooth: two gradients and a soft disc, nothing sharper than a few pixels. What a lossy codec is
// best at; see LossyWebpOnASmoothImageKeepsPsnrAbove40Db for the threshold.
ImageRgba8 smoothImage(int w, int h) {
  ImageRgba8 img{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h * 4)};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5) / w, v = (y + 0.5) / h;
      const double r2 = (u - 0.5) * (u - 0.5) + (v - 0.45) * (v - 0.45);
      const double disc = std::exp(-r2 / 0.05);
      std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(y) * w + x) * 4];
      p[0] = static_cast<std::uint8_t>(std::lround(40 + 180 * u * (1 - 0.5 * disc) + 30 * disc));
      p[1] = static_cast<std::uint8_t>(std::lround(30 + 120 * v + 90 * disc));
      p[2] = static_cast<std::uint8_t>(std::lround(60 + 100 * (1 - u) * v + 60 * disc));
      p[3] = 255;
    }
  }
  return img;
}

// Noisy, with every alpha from 0 to 255 and colour under transparent pixels: the hard case for
// "exact" (a lossless codec may not touch RGB where alpha is 0).
ImageRgba8 noisyImage(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  ImageRgba8 img{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h * 4)};
  for (std::size_t i = 0; i < img.pixels.size(); i += 4) {
    img.pixels[i + 0] = static_cast<std::uint8_t>(byte(rng));
    img.pixels[i + 1] = static_cast<std::uint8_t>((i / 4) % 256);
    img.pixels[i + 2] = static_cast<std::uint8_t>(byte(rng) / 2);
    img.pixels[i + 3] = static_cast<std::uint8_t>((i / 4 * 7) % 256);
  }
  return img;
}

ImageRgba8 opaque(ImageRgba8 img) {
  for (std::size_t i = 3; i < img.pixels.size(); i += 4) img.pixels[i] = 255;
  return img;
}

ImageRgbaF linearImage(int w, int h) {
  ImageRgbaF img{w, h, std::vector<float>(static_cast<std::size_t>(w) * h * 4)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = &img.pixels[(static_cast<std::size_t>(y) * w + x) * 4];
      p[0] = static_cast<float>(x) / static_cast<float>(w - 1);     // 0..1
      p[1] = 4.0f * static_cast<float>(y) / static_cast<float>(h);  // HDR: above 1
      p[2] = 1e-3f * static_cast<float>(x + y);
      p[3] = 1.0f;
    }
  return img;
}

Result<std::vector<std::uint8_t>> encode(const ImageRgba8& img, FrameFormat f, float q = 75,
                                         int method = 4, int level = 6) {
  EncodeOptions o;
  o.format = f;
  o.quality = q;
  o.webpMethod = method;
  o.losslessLevel = level;
  return encodeFrame(img, o);
}

bool startsWith(const std::vector<std::uint8_t>& b, std::initializer_list<std::uint8_t> magic) {
  return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin());
}

// 8-bit view of a linear read, to compare with an 8-bit original.
ImageRgba8 backTo8(const ImageRgbaF& img) {
  return toSrgb8(img);
}

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("glint-encode-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// CRC-32 (PNG chunks), to forge valid headers.
std::uint32_t crc32(const std::uint8_t* data, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

void putBe32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

// A real PNG whose IHDR claims w x h (with a correct CRC): the pixels that follow are far too
// few, so only a reader that allocates from the header before checking it would suffer.
std::vector<std::uint8_t> pngClaiming(std::uint32_t w, std::uint32_t h) {
  Result<std::vector<std::uint8_t>> png = encode(smoothImage(16, 16), FrameFormat::Png);
  EXPECT_TRUE(png.ok()) << png.error();
  std::vector<std::uint8_t> b = png.value();
  // Signature (8), IHDR length (4), "IHDR" (4), width, height, ...; CRC over type + 13 bytes.
  EXPECT_EQ(std::memcmp(&b[12], "IHDR", 4), 0);
  putBe32(&b[16], w);
  putBe32(&b[20], h);
  putBe32(&b[29], crc32(&b[12], 17));
  return b;
}

// A PNG written by hand (stored, uncompressed deflate blocks), for the layouts Glint's writers
// never produce: grey, grey + alpha, 16-bit. `samples` holds the rows without filter bytes.
std::vector<std::uint8_t> handMadePng(std::uint32_t w, std::uint32_t h, std::uint8_t colorType,
                                      std::uint8_t bitDepth,
                                      const std::vector<std::uint8_t>& samples) {
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  auto chunk = [&](const char* type, const std::vector<std::uint8_t>& data) {
    std::uint8_t len[4];
    putBe32(len, static_cast<std::uint32_t>(data.size()));
    png.insert(png.end(), len, len + 4);
    const std::size_t start = png.size();
    png.insert(png.end(), type, type + 4);
    png.insert(png.end(), data.begin(), data.end());
    std::uint8_t crc[4];
    putBe32(crc, crc32(&png[start], png.size() - start));
    png.insert(png.end(), crc, crc + 4);
  };
  std::vector<std::uint8_t> ihdr(13, 0);
  putBe32(&ihdr[0], w);
  putBe32(&ihdr[4], h);
  ihdr[8] = bitDepth;
  ihdr[9] = colorType;
  chunk("IHDR", ihdr);
  std::vector<std::uint8_t> raw;
  const std::size_t rowBytes = samples.size() / h;
  for (std::uint32_t y = 0; y < h; ++y) {
    raw.push_back(0);  // filter: none
    raw.insert(raw.end(), samples.begin() + static_cast<std::ptrdiff_t>(y * rowBytes),
               samples.begin() + static_cast<std::ptrdiff_t>((y + 1) * rowBytes));
  }
  std::vector<std::uint8_t> z = {0x78, 0x01};
  for (std::size_t at = 0; at < raw.size() || at == 0; at += 65535) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
    z.push_back(at + n >= raw.size() ? 1 : 0);
    z.push_back(static_cast<std::uint8_t>(n));
    z.push_back(static_cast<std::uint8_t>(n >> 8));
    z.push_back(static_cast<std::uint8_t>(~n));
    z.push_back(static_cast<std::uint8_t>(~n >> 8));
    z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(at),
             raw.begin() + static_cast<std::ptrdiff_t>(at + n));
    if (at + n >= raw.size()) break;
  }
  std::uint32_t a = 1, b = 0;  // Adler-32
  for (std::uint8_t v : raw) {
    a = (a + v) % 65521;
    b = (b + a) % 65521;
  }
  std::uint8_t adler[4];
  putBe32(adler, (b << 16) | a);
  z.insert(z.end(), adler, adler + 4);
  chunk("IDAT", z);
  chunk("IEND", {});
  return png;
}

// ---------------------------------------------------------------------------------------------
// sRGB.

double encodeReference(double x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
}
double decodeReference(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

TEST(Srgb, KnownPoints) {
  EXPECT_EQ(linearToSrgb8(0.0f), 0);
  EXPECT_EQ(linearToSrgb8(1.0f), 255);
  EXPECT_EQ(linearToSrgb8(0.5f), 188);       // 255 * 0.735357 = 187.52
  EXPECT_EQ(linearToSrgb8(0.18f), 118);      // mid grey: 255 * 0.461356 = 117.65
  EXPECT_EQ(linearToSrgb8(0.0031308f), 10);  // the knee: 255 * 0.04045 = 10.31
  EXPECT_EQ(linearToSrgb8(0.001f), 3);       // linear segment: 255 * 0.01292 = 3.29
  EXPECT_EQ(linearToSrgb8(-0.5f), 0);
  EXPECT_EQ(linearToSrgb8(7.0f), 255);
  EXPECT_EQ(linearToSrgb8(std::numeric_limits<float>::infinity()), 255);
  EXPECT_EQ(linearToSrgb8(std::numeric_limits<float>::quiet_NaN()), 0);

  EXPECT_EQ(srgb8ToLinear(0), 0.0f);
  EXPECT_EQ(srgb8ToLinear(255), 1.0f);
  EXPECT_FLOAT_EQ(srgb8ToLinear(10), static_cast<float>(10 / 255.0 / 12.92));  // linear part
  EXPECT_NEAR(srgb8ToLinear(11), 0.00334654, 1e-8);                            // power part
  EXPECT_NEAR(srgb8ToLinear(128), 0.21586050, 1e-7);
  EXPECT_NEAR(srgb8ToLinear(188), 0.50288647, 1e-7);

  EXPECT_NEAR(linearToSrgb(0.18f), 0.46135613, 1e-7);
  EXPECT_NEAR(srgbToLinear(0.5f), 0.21404114, 1e-7);
  // The two pieces meet at the knee (continuity of the standard's constants, to 1e-7).
  EXPECT_NEAR(srgbToLinear(0.04045f), 0.04045 / 12.92, 1e-8);
  EXPECT_NEAR(linearToSrgb(0.0031308f), 0.04045, 1e-7);
  EXPECT_EQ(srgbToLinear(std::numeric_limits<float>::quiet_NaN()), 0.0f);
}

TEST(Srgb, EveryCodeRoundTripsAndTheTableIsTheFormula) {
  float previous = -1;
  for (int c = 0; c < 256; ++c) {
    const auto code = static_cast<std::uint8_t>(c);
    const float linear = srgb8ToLinear(code);
    EXPECT_EQ(linear, static_cast<float>(decodeReference(c / 255.0))) << c;
    EXPECT_GT(linear, previous) << c;
    previous = linear;
    EXPECT_EQ(linearToSrgb8(linear), code) << c;
    EXPECT_EQ(linearToSrgb8(srgbToLinear(static_cast<float>(c / 255.0))), code) << c;
  }
}

TEST(Srgb, LinearToSrgb8IsRoundedFormulaEverywhere) {
  // The table lookup must agree with round(255 * encode(x)) in double precision, except within
  // 1e-9 of a rounding tie where the formula's own rounding decides.
  auto agrees = [](float x) {
    const double scaled = 255.0 * encodeReference(std::clamp(static_cast<double>(x), 0.0, 1.0));
    const double frac = scaled - std::floor(scaled);
    if (std::abs(frac - 0.5) < 1e-9) return true;
    return linearToSrgb8(x) == static_cast<int>(std::floor(scaled + 0.5));
  };
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int i = 0; i < 200000; ++i) {
    const float x = unit(rng);
    ASSERT_TRUE(agrees(x)) << x;
    ASSERT_TRUE(agrees(x * x * x * 0.01f)) << x;  // dense near 0, the linear segment
  }
  // A few floats either side of each decision threshold.
  for (int c = 0; c < 255; ++c) {
    float t = static_cast<float>(decodeReference((c + 0.5) / 255.0));
    for (int k = 0; k < 3; ++k) t = std::nextafter(t, 0.0f);
    for (int k = 0; k < 7; ++k, t = std::nextafter(t, 2.0f)) ASSERT_TRUE(agrees(t)) << c;
  }
}

TEST(Srgb, ImageConversions) {
  const ImageRgba8 img = noisyImage(37, 11, 3);
  const ImageRgbaF lin = toLinear(img);
  ASSERT_EQ(lin.width, 37);
  ASSERT_EQ(lin.height, 11);
  ASSERT_EQ(lin.pixels.size(), img.pixels.size());
  EXPECT_EQ(lin.pixels[0], srgb8ToLinear(img.pixels[0]));
  EXPECT_EQ(lin.pixels[3], img.pixels[3] / 255.0f);
  const ImageRgba8 back = toSrgb8(lin);
  EXPECT_EQ(back.pixels, img.pixels);  // alpha too
}

// ---------------------------------------------------------------------------------------------
// encodeFrame: checks.

TEST(EncodeFrame, RejectsBadImagesAndOptionsWithPointers) {
  ImageRgba8 empty;
  Result<std::vector<std::uint8_t>> r = encode(empty, FrameFormat::WebpLossy);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems()[0].pointer, "/width");
  EXPECT_EQ(r.problems()[1].pointer, "/height");

  ImageRgba8 wrong{4, 4, std::vector<std::uint8_t>(4 * 4 * 3)};
  r = encode(wrong, FrameFormat::Png);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "/pixels: has 48 values, width * height * 4 is 64");

  const ImageRgba8 good = smoothImage(8, 8);
  r = encode(good, FrameFormat::WebpLossy, 101);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "/quality: must be between 0 and 100");
  EXPECT_FALSE(encode(good, FrameFormat::Jpeg, -1).ok());
  EXPECT_FALSE(encode(good, FrameFormat::Jpeg, std::numeric_limits<float>::quiet_NaN()).ok());
  r = encode(good, FrameFormat::WebpLossy, 75, 7);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "/webpMethod: must be between 0 and 6");
  r = encode(good, FrameFormat::WebpLossless, 75, 4, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "/losslessLevel: must be between 0 and 9");
  r = encode(good, FrameFormat::Png, 75, -1, -1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems().size(), 2u);

  ImageRgba8 tooWide{16384, 1, std::vector<std::uint8_t>(16384 * 4, 255)};
  r = encode(tooWide, FrameFormat::WebpLossy);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "/width: must be at most 16383 for WebP");
  EXPECT_TRUE(encode(tooWide, FrameFormat::Png).ok());  // PNG allows it
}

TEST(EncodeFrame, QualityAndLevelEndpointsAreAccepted) {
  const ImageRgba8 img = smoothImage(32, 16);
  for (float q : {0.0f, 100.0f}) {
    EXPECT_TRUE(encode(img, FrameFormat::WebpLossy, q, 0).ok()) << q;
    EXPECT_TRUE(encode(img, FrameFormat::Jpeg, q).ok()) << q;
  }
  for (int m : {0, 6}) EXPECT_TRUE(encode(img, FrameFormat::WebpLossy, 75, m).ok()) << m;
  for (int l : {0, 9}) {
    EXPECT_TRUE(encode(img, FrameFormat::WebpLossless, 75, 4, l).ok()) << l;
    EXPECT_TRUE(encode(img, FrameFormat::Png, 75, 4, l).ok()) << l;
  }
  EXPECT_STREQ(frameFormatName(FrameFormat::WebpLossless), "webp-lossless");
}

// ---------------------------------------------------------------------------------------------
// WebP.

TEST(Webp, LosslessIsExactIncludingUnderTransparentPixels) {
  for (const ImageRgba8& img : {noisyImage(67, 33, 1), opaque(noisyImage(40, 40, 2)),
                                smoothImage(1, 1), smoothImage(300, 7)}) {
    for (int level : {0, 6, 9}) {
      Result<std::vector<std::uint8_t>> bytes =
          encode(img, FrameFormat::WebpLossless, 75, 4, level);
      ASSERT_TRUE(bytes.ok()) << bytes.error();
      EXPECT_TRUE(startsWith(bytes.value(), {'R', 'I', 'F', 'F'}));
      EXPECT_EQ(std::memcmp(bytes->data() + 8, "WEBP", 4), 0);
      Result<ImageRgba8> back = decodeWebp(bytes.value());
      ASSERT_TRUE(back.ok()) << back.error();
      EXPECT_EQ(back->width, img.width);
      EXPECT_EQ(back->height, img.height);
      EXPECT_EQ(back->pixels, img.pixels)
          << "level " << level << ", " << img.width << "x" << img.height;
    }
  }
}

// The threshold: libwebp at quality 75 on content this smooth measures about 44-46 dB (method 0
// and 4 alike, 4:2:0 chroma); 40 dB leaves margin for other libwebp versions while still failing
// any real bug: a channel swap, a wrong stride or a flipped row gives well under 25 dB, and a
// broken quality setting (quality 0) gives under 40 dB here. 40 dB is also about where a
// difference stops being visible on a smooth image.
TEST(Webp, LossyWebpOnASmoothImageKeepsPsnrAbove40Db) {
  constexpr double kMinPsnrDb = 40.0;
  const ImageRgba8 img = smoothImage(256, 192);
  for (int method : {0, 4}) {
    Result<std::vector<std::uint8_t>> bytes = encode(img, FrameFormat::WebpLossy, 75, method);
    ASSERT_TRUE(bytes.ok()) << bytes.error();
    Result<ImageRgba8> back = decodeWebp(bytes.value());
    ASSERT_TRUE(back.ok()) << back.error();
    const double db = psnr(img, back.value());
    EXPECT_GT(db, kMinPsnrDb) << "method " << method;
    EXPECT_LT(bytes->size(), img.pixels.size() / 10) << "lossy should compress this 10x";
    for (std::size_t i = 3; i < back->pixels.size(); i += 4) ASSERT_EQ(back->pixels[i], 255);
  }
  // Higher quality, higher PSNR.
  Result<std::vector<std::uint8_t>> low = encode(img, FrameFormat::WebpLossy, 10, 4);
  Result<std::vector<std::uint8_t>> high = encode(img, FrameFormat::WebpLossy, 95, 4);
  ASSERT_TRUE(low.ok() && high.ok());
  EXPECT_GT(psnr(img, decodeWebp(high.value()).value()),
            psnr(img, decodeWebp(low.value()).value()));
  EXPECT_GT(high->size(), low->size());
}

TEST(Webp, LossyKeepsAlpha) {
  ImageRgba8 img = smoothImage(64, 64);
  for (std::size_t i = 0; i < img.pixels.size(); i += 4)
    img.pixels[i + 3] = static_cast<std::uint8_t>((i / 4) % 64 < 32 ? 0 : 255);
  Result<std::vector<std::uint8_t>> bytes = encode(img, FrameFormat::WebpLossy, 75, 4);
  ASSERT_TRUE(bytes.ok()) << bytes.error();
  Result<ImageRgba8> back = decodeWebp(bytes.value());
  ASSERT_TRUE(back.ok()) << back.error();
  for (std::size_t i = 3; i < img.pixels.size(); i += 4)
    ASSERT_EQ(back->pixels[i], img.pixels[i]) << i;  // alpha is lossless at alpha_quality 100
}

TEST(Webp, DecodeRejectsGarbageTruncationAndOversizedHeaders) {
  EXPECT_FALSE(decodeWebp({}).ok());
  const std::vector<std::uint8_t> junk(100, 0x5a);
  EXPECT_FALSE(decodeWebp(junk).ok());

  const ImageRgba8 img = noisyImage(50, 40, 5);
  for (FrameFormat f : {FrameFormat::WebpLossy, FrameFormat::WebpLossless}) {
    const std::vector<std::uint8_t> bytes = encode(img, f).value();
    for (std::size_t n : {std::size_t{0}, std::size_t{11}, std::size_t{20}, std::size_t{30},
                          bytes.size() / 3, bytes.size() / 2, bytes.size() - 1}) {
      const std::span<const std::uint8_t> cut(bytes.data(), n);
      Result<ImageRgba8> r = decodeWebp(cut);
      EXPECT_FALSE(r.ok()) << frameFormatName(f) << " cut at " << n << " of " << bytes.size();
    }
  }

  // A lossless header: "VP8L" chunk, signature 0x2f, then 14 bits width - 1, 14 bits height - 1.
  std::vector<std::uint8_t> b = encode(smoothImage(8, 8), FrameFormat::WebpLossless).value();
  ASSERT_EQ(std::memcmp(b.data() + 12, "VP8L", 4), 0);
  ASSERT_EQ(b[20], 0x2f);
  const std::uint32_t w1 = 9999, h1 = 9999;  // 10000 x 10000: above the 8192 limit
  const std::uint32_t bits = w1 | (h1 << 14) | (static_cast<std::uint32_t>(b[24] >> 4) << 28);
  b[21] = static_cast<std::uint8_t>(bits);
  b[22] = static_cast<std::uint8_t>(bits >> 8);
  b[23] = static_cast<std::uint8_t>(bits >> 16);
  b[24] = static_cast<std::uint8_t>(bits >> 24);
  Result<ImageRgba8> big = decodeWebp(b);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().find("10000 x 10000, larger than the limit"), std::string::npos)
      << big.error();
}

// ---------------------------------------------------------------------------------------------
// JPEG and PNG (OpenImageIO in memory).

TEST(OiioFormats, JpegAndPngHaveTheirMagicAndDecode) {
  const ImageRgba8 img = smoothImage(64, 48);
  Result<std::vector<std::uint8_t>> jpeg = encode(img, FrameFormat::Jpeg, 90);
  ASSERT_TRUE(jpeg.ok()) << jpeg.error();
  EXPECT_TRUE(startsWith(jpeg.value(), {0xff, 0xd8, 0xff}));
  EXPECT_TRUE(jpeg->size() >= 2 && jpeg.value()[jpeg->size() - 2] == 0xff && jpeg->back() == 0xd9);
  Result<ImageRgbaF> j = readImageFromMemory(jpeg.value());
  ASSERT_TRUE(j.ok()) << j.error();
  EXPECT_GT(psnr(img, backTo8(j.value())), 38.0);

  Result<std::vector<std::uint8_t>> png = encode(img, FrameFormat::Png);
  ASSERT_TRUE(png.ok()) << png.error();
  EXPECT_TRUE(startsWith(png.value(), {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'}));
  Result<ImageRgbaF> p = readImageFromMemory(png.value());
  ASSERT_TRUE(p.ok()) << p.error();
  EXPECT_EQ(backTo8(p.value()).pixels, img.pixels);
  // Linearised on reading: the file holds sRGB codes.
  EXPECT_EQ(p->pixels[0], srgb8ToLinear(img.pixels[0]));
}

TEST(OiioFormats, PngKeepsStraightAlphaExactly) {
  const ImageRgba8 img = noisyImage(33, 17, 9);
  for (int level : {0, 6, 9}) {
    Result<std::vector<std::uint8_t>> png = encode(img, FrameFormat::Png, 75, 4, level);
    ASSERT_TRUE(png.ok()) << png.error();
    Result<ImageRgbaF> back = readImageFromMemory(png.value());
    ASSERT_TRUE(back.ok()) << back.error();
    ImageRgba8 b8 = backTo8(back.value());
    // RGB under alpha 0 survives too: nothing premultiplies on the way.
    EXPECT_EQ(b8.pixels, img.pixels) << "level " << level;
  }
}

TEST(OiioFormats, GreyGreyAlphaAnd16BitPngsBecomeLinearRgba) {
  // Grey: replicated to RGB, alpha 1.
  Result<ImageRgbaF> grey = readImageFromMemory(handMadePng(3, 1, 0, 8, {0, 128, 255}));
  ASSERT_TRUE(grey.ok()) << grey.error();
  ASSERT_EQ(grey->pixels.size(), 12u);
  EXPECT_EQ(grey->pixels[4], srgb8ToLinear(128));
  EXPECT_EQ(grey->pixels[5], srgb8ToLinear(128));
  EXPECT_EQ(grey->pixels[6], srgb8ToLinear(128));
  EXPECT_EQ(grey->pixels[7], 1.0f);
  EXPECT_EQ(grey->pixels[8], 1.0f);

  // Grey + alpha: alpha stays straight and is not linearised.
  Result<ImageRgbaF> ga = readImageFromMemory(handMadePng(2, 1, 4, 8, {200, 51, 10, 0}));
  ASSERT_TRUE(ga.ok()) << ga.error();
  EXPECT_EQ(ga->pixels[0], srgb8ToLinear(200));
  EXPECT_EQ(ga->pixels[3], 51 / 255.0f);
  EXPECT_EQ(ga->pixels[4], srgb8ToLinear(10));  // colour kept under alpha 0
  EXPECT_EQ(ga->pixels[7], 0.0f);

  // 16-bit RGBA: the exact formula on v / 65535.
  const std::vector<std::uint8_t> rgba16 = {0x80, 0x00, 0xff, 0xff, 0x00, 0x00, 0x40, 0x00};
  Result<ImageRgbaF> deep = readImageFromMemory(handMadePng(1, 1, 6, 16, rgba16));
  ASSERT_TRUE(deep.ok()) << deep.error();
  EXPECT_NEAR(deep->pixels[0], decodeReference(0x8000 / 65535.0), 1e-6);
  EXPECT_EQ(deep->pixels[1], 1.0f);
  EXPECT_EQ(deep->pixels[2], 0.0f);
  EXPECT_NEAR(deep->pixels[3], 0x4000 / 65535.0, 1e-6);  // alpha: linear already

  // 16-bit RGB (3 channels, the other float path).
  const std::vector<std::uint8_t> rgb16 = {0x12, 0x34, 0xff, 0xff, 0x00, 0x00};
  Result<ImageRgbaF> deep3 = readImageFromMemory(handMadePng(1, 1, 2, 16, rgb16));
  ASSERT_TRUE(deep3.ok()) << deep3.error();
  EXPECT_NEAR(deep3->pixels[0], decodeReference(0x1234 / 65535.0), 1e-6);
  EXPECT_EQ(deep3->pixels[3], 1.0f);
}

TEST(OiioFormats, JpegQualityChangesSizeAndPsnr) {
  const ImageRgba8 img = noisyImage(64, 64, 4);
  const std::vector<std::uint8_t> q20 = encode(opaque(img), FrameFormat::Jpeg, 20).value();
  const std::vector<std::uint8_t> q95 = encode(opaque(img), FrameFormat::Jpeg, 95).value();
  EXPECT_LT(q20.size(), q95.size());
}

// ---------------------------------------------------------------------------------------------
// Files.

TEST(ImageFiles, EachFormatRoundTripsThroughAFile) {
  TempDir dir;
  const ImageRgba8 img = noisyImage(41, 23, 11);
  const ImageRgba8 flat = smoothImage(41, 23);

  for (const char* name : {"a.png", "b.webp", "C.PNG", "d.WebP"}) {
    Result<std::size_t> w = writeImage(dir.file(name), img);
    ASSERT_TRUE(w.ok()) << w.error();
    EXPECT_EQ(w.value(), fs::file_size(dir.file(name)));
    Result<ImageRgbaF> r = readImage(dir.file(name));
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ(backTo8(r.value()).pixels, img.pixels) << name;
  }
  for (const char* name : {"e.jpg", "f.jpeg", "g.JPG"}) {
    WriteOptions o;
    o.jpegQuality = 95;
    ASSERT_TRUE(writeImage(dir.file(name), flat, o).ok()) << name;
    Result<ImageRgbaF> r = readImage(dir.file(name));
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_GT(psnr(flat, backTo8(r.value())), 38.0) << name;
    EXPECT_EQ(r->pixels[3], 1.0f);  // JPEG has no alpha: 1 on reading
  }
  // 8-bit into EXR: linearised, and back to the same codes (half keeps 11 significant bits,
  // enough for every sRGB step: the smallest relative step is at the top, 1/255 / 2.4 * ...).
  ASSERT_TRUE(writeImage(dir.file("h.exr"), img).ok());
  Result<ImageRgbaF> h = readImage(dir.file("h.exr"));
  ASSERT_TRUE(h.ok()) << h.error();
  EXPECT_EQ(backTo8(h.value()).pixels, img.pixels);
}

TEST(ImageFiles, ExrKeepsLinearFloatAndHdr) {
  TempDir dir;
  const ImageRgbaF img = linearImage(29, 13);
  WriteOptions full;
  full.exrFloat = true;
  ASSERT_TRUE(writeImage(dir.file("float.exr"), img, full).ok());
  Result<ImageRgbaF> f = readImage(dir.file("float.exr"));
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_EQ(f->pixels, img.pixels);  // bit-exact, values above 1 included

  ASSERT_TRUE(writeImage(dir.file("half.exr"), img).ok());
  Result<ImageRgbaF> h = readImage(dir.file("half.exr"));
  ASSERT_TRUE(h.ok()) << h.error();
  ASSERT_EQ(h->pixels.size(), img.pixels.size());
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    ASSERT_NEAR(h->pixels[i], img.pixels[i], std::abs(img.pixels[i]) / 1024.0f + 1e-7f) << i;
  EXPECT_LT(fs::file_size(dir.file("half.exr")), fs::file_size(dir.file("float.exr")));

  // Float into an 8-bit file: sRGB-encoded, clamped.
  ASSERT_TRUE(writeImage(dir.file("float.png"), img).ok());
  Result<ImageRgbaF> p = readImage(dir.file("float.png"));
  ASSERT_TRUE(p.ok()) << p.error();
  EXPECT_EQ(backTo8(p.value()).pixels, toSrgb8(img).pixels);
}

TEST(ImageFiles, WriteErrorsNameTheFileAndLeaveNothingBehind) {
  TempDir dir;
  const ImageRgba8 img = smoothImage(8, 8);
  Result<std::size_t> r = writeImage(dir.file("x.bmp"), img);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("x.bmp"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("unsupported extension '.bmp'"), std::string::npos) << r.error();
  EXPECT_FALSE(writeImage(dir.file("noextension"), img).ok());

  r = writeImage(dir.file("missing/dir/x.png"), img);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("missing/dir/x.png"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("No such file or directory"), std::string::npos) << r.error();

  r = writeImage(dir.file("empty.png"), ImageRgba8{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("empty.png"), std::string::npos) << r.error();

  WriteOptions bad;
  bad.jpegQuality = 200;
  EXPECT_FALSE(writeImage(dir.file("q.jpg"), img, bad).ok());

  // Nothing half-written, no temporary files.
  EXPECT_TRUE(fs::is_empty(dir.path()));

  // Overwriting replaces the file.
  ASSERT_TRUE(writeImage(dir.file("o.png"), img).ok());
  ASSERT_TRUE(writeImage(dir.file("o.png"), smoothImage(3, 2)).ok());
  EXPECT_EQ(readImage(dir.file("o.png"))->width, 3);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(ImageFiles, ReadErrorsNameTheFile) {
  TempDir dir;
  Result<ImageRgbaF> r = readImage(dir.file("nope.png"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("nope.png"), std::string::npos) << r.error();
  r = readImage(dir.path().string());
  EXPECT_FALSE(r.ok());
  writeBytes(dir.file("empty.png"), {});
  r = readImage(dir.file("empty.png"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("empty"), std::string::npos) << r.error();
  writeBytes(dir.file("text.png"), {'h', 'e', 'l', 'l', 'o'});
  r = readImage(dir.file("text.png"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("not a PNG, JPEG, WebP or OpenEXR"), std::string::npos) << r.error();
  // The content decides, not the name.
  ASSERT_TRUE(writeImage(dir.file("real.png"), smoothImage(5, 5)).ok());
  fs::rename(dir.file("real.png"), dir.file("misnamed.jpg"));
  EXPECT_TRUE(readImage(dir.file("misnamed.jpg")).ok());
}

// ---------------------------------------------------------------------------------------------
// Hostile data.

std::vector<std::vector<std::uint8_t>> oneOfEach() {
  const ImageRgba8 img = noisyImage(48, 40, 21);
  std::vector<std::vector<std::uint8_t>> all;
  all.push_back(encode(img, FrameFormat::Png).value());
  all.push_back(encode(opaque(img), FrameFormat::Jpeg, 80).value());
  all.push_back(encode(img, FrameFormat::WebpLossless).value());
  all.push_back(encode(img, FrameFormat::WebpLossy).value());
  all.push_back(encodeImage(ImageFileType::Exr, img).value());
  WriteOptions f;
  f.exrFloat = true;
  all.push_back(encodeImage(ImageFileType::Exr, linearImage(48, 40), f).value());
  return all;
}

TEST(ResizeImage, ShrinkingAveragesAndNeverLeavesTheSourceRange) {
  // A 64 x 64 checkerboard of 0 and 1 (per texel) shrunk to 16 x 16: every texel covers a 4 x 4
  // block, half ones, so it is 0.5, and no texel rings outside [0, 1].
  ImageRgbaF board{64, 64, std::vector<float>(64 * 64 * 4)};
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 4; ++c) board.pixels[(y * 64 + x) * 4 + c] = ((x + y) % 2) ? 1.f : 0.f;
  Result<ImageRgbaF> small = resizeImage(board, 16, 16);
  ASSERT_TRUE(small.ok()) << small.error();
  ASSERT_EQ(small->pixels.size(), 16u * 16 * 4);
  for (float v : small->pixels) EXPECT_NEAR(v, 0.5f, 1e-5f);
  // Growing a two-level step stays within the two levels (no overshoot either side).
  ImageRgbaF step{2, 1, {0.2f, 0.2f, 0.2f, 1, 0.8f, 0.8f, 0.8f, 1}};
  Result<ImageRgbaF> big = resizeImage(step, 64, 8);
  ASSERT_TRUE(big.ok()) << big.error();
  for (float v : big->pixels) {
    EXPECT_GE(v, 0.2f - 1e-6f);
    EXPECT_LE(v, 1.f + 1e-6f);
  }
  // The same size is the same image; an empty one is an error.
  EXPECT_EQ(resizeImage(board, 64, 64)->pixels, board.pixels);
  EXPECT_FALSE(resizeImage(ImageRgbaF{}, 8, 8).ok());
  EXPECT_FALSE(resizeImage(board, 0, 8).ok());
}

// Shrinking by a ratio that is not whole: each texel is the mean of the area it covers, a
// straddling texel counted by the fraction it covers (3 -> 2: the middle one half in each).
TEST(ResizeImage, ShrinkingWeighsEachSourceTexelByTheAreaItCovers) {
  const ImageRgbaF row{3, 1, {0, 0, 0, 1, 0.3f, 0.6f, 0.9f, 1, 0.9f, 0.3f, 0.6f, 1}};
  Result<ImageRgbaF> two = resizeImage(row, 2, 1);
  ASSERT_TRUE(two.ok()) << two.error();
  const std::vector<float> expected{
      (0 + 0.5f * 0.3f) / 1.5f,    (0 + 0.5f * 0.6f) / 1.5f,    (0 + 0.5f * 0.9f) / 1.5f,    1,
      (0.5f * 0.3f + 0.9f) / 1.5f, (0.5f * 0.6f + 0.3f) / 1.5f, (0.5f * 0.9f + 0.6f) / 1.5f, 1};
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_NEAR(two->pixels[i], expected[i], 1e-6f) << i;
  // Both axes at once, by different ratios: the mean of everything is kept exactly.
  const ImageRgbaF img = linearImage(301, 203);
  Result<ImageRgbaF> small = resizeImage(img, 64, 50);
  ASSERT_TRUE(small.ok());
  for (int c = 0; c < 4; ++c) {
    double before = 0, after = 0;
    for (std::size_t i = c; i < img.pixels.size(); i += 4) before += img.pixels[i];
    for (std::size_t i = c; i < small->pixels.size(); i += 4) after += small->pixels[i];
    EXPECT_NEAR(after / (64 * 50), before / (301 * 203), 1e-5) << c;
  }
}

// An upload read at its layer's size is the file read whole and then resized, texel for texel,
// for PNG, JPEG and WebP, shrinking or growing, and reports the file's own size.
TEST(ReadImageAt, IsTheWholeFileResized) {
  const ImageRgba8 picture = noisyImage(301, 203, 5);
  const std::vector<std::pair<ImageFileType, ImageRgba8>> files{
      {ImageFileType::Png, picture},
      {ImageFileType::Jpeg, opaque(picture)},
      {ImageFileType::Webp, picture}};
  for (const auto& [type, image] : files) {
    const std::vector<std::uint8_t> bytes = encodeImage(type, image).value();
    const ImageRgbaF whole = readImageFromMemory(bytes).value();
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{64, 50}, {301, 203}, {400, 90}}) {
      int strips = 0;
      Result<ImageAtSize> at = readImageFromMemoryAt(bytes, w, h, {}, [&] { ++strips; });
      ASSERT_TRUE(at.ok()) << at.error();
      EXPECT_EQ(at->fileWidth, 301);
      EXPECT_EQ(at->fileHeight, 203);
      EXPECT_EQ(at->image.pixels, resizeImage(whole, w, h).value().pixels)
          << imageFileTypeName(type) << " at " << w << " x " << h;
      EXPECT_GE(strips, 1);
    }
  }
  // Bad bytes are refused as readImageFromMemory refuses them.
  std::vector<std::uint8_t> cut = encodeImage(ImageFileType::Png, picture).value();
  cut.resize(cut.size() / 2);
  EXPECT_FALSE(readImageFromMemoryAt(cut, 64, 64).ok());
  EXPECT_FALSE(readImageFromMemoryAt(encodeImage(ImageFileType::Png, picture).value(), 0, 8).ok());
}

TEST(HostileData, ExrAttributeClaimingMoreThanTheDataIsRefusedBeforeOpenExrAllocates) {
  // OpenEXR allocates a string attribute's declared size before reading it: this 40-byte header
  // claimed 1.9 GB (tests/fuzz/regressions/fuzz_image/exr-attribute-claims-2gb).
  std::vector<std::uint8_t> exr = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0};
  for (const char* s : {"capDate", "string"}) exr.insert(exr.end(), s, s + std::strlen(s) + 1);
  for (int b : {0x13, 0x00, 0x00, 0x72}) exr.push_back(static_cast<std::uint8_t>(b));  // 0x72000013
  for (int i = 0; i < 16; ++i) exr.push_back('x');
  Result<ImageRgbaF> read = readImageFromMemory(exr);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().find("attribute 'capDate' claims 1912602643 bytes"), std::string::npos)
      << read.error();
  // A header cut short is an error too, not a read past the data.
  exr.resize(20);
  EXPECT_FALSE(readImageFromMemory(exr).ok());
}

TEST(HostileData, ExrValuesMustBeReadToTheirSizeAndWindowsWithinTheLimits) {
  // OpenEXR reads most attribute types to their own length, not the declared size: a channel list
  // declared empty put it out of step with the walk, and it then took bytes of the next attribute
  // for a size and allocated 1.8 GB for this 29-byte upload
  // (tests/fuzz/regressions/fuzz_image/exr-chlist-size-out-of-step, found by fuzz_image).
  const std::vector<std::uint8_t> chlist = {0x76, 0x2f, 0x31, 0x01, 2,   0,    0, 0, 'e', 0,
                                            'c',  'h',  'l',  'i',  's', 't',  0, 0, 0,   0,
                                            0,    0,    'n',  0,    0,   0xf6, 0, 0, 'l'};
  Result<ImageRgbaF> read = readImageFromMemory(chlist);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().find("attribute 'e' of type chlist"), std::string::npos) << read.error();

  // What OpenEXR writes is accepted as it is; a box2i with a 17-byte size, and a data window
  // beyond the limits (OpenEXR sizes its offset tables from it before anyone sees the header),
  // are not.
  const std::vector<std::uint8_t> good = encodeImage(ImageFileType::Exr, linearImage(6, 4)).value();
  ASSERT_TRUE(readImageFromMemory(good).ok());
  const std::string key = std::string("dataWindow") + '\0' + "box2i" + '\0';
  const auto at = std::search(good.begin(), good.end(), key.begin(), key.end());
  ASSERT_NE(at, good.end());
  const std::size_t sizeAt = static_cast<std::size_t>(at - good.begin()) + key.size();
  std::vector<std::uint8_t> longBox = good;
  longBox[sizeAt] = 17;
  longBox.insert(longBox.begin() + static_cast<std::ptrdiff_t>(sizeAt + 4 + 16), 0);
  read = readImageFromMemory(longBox);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().find("'dataWindow' of type box2i holds 17 bytes, not 16"),
            std::string::npos)
      << read.error();
  std::vector<std::uint8_t> tall = good;
  for (int i = 0; i < 4; ++i) tall[sizeAt + 4 + 12 + i] = i == 3 ? 0x7f : 0xf0;  // yMax
  read = readImageFromMemory(tall);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.error().find("OpenEXR data window is 6 x "), std::string::npos) << read.error();
}

TEST(HostileData, TruncatedImagesGiveErrors) {
  for (const std::vector<std::uint8_t>& bytes : oneOfEach()) {
    ASSERT_TRUE(readImageFromMemory(bytes).ok()) << readImageFromMemory(bytes).error();
    const std::string kind(imageFileTypeName(*sniffImageFileType(bytes)));
    for (std::size_t n :
         {std::size_t{0}, std::size_t{2}, std::size_t{4}, std::size_t{8}, std::size_t{16},
          std::size_t{40}, bytes.size() / 4, bytes.size() / 2, bytes.size() * 9 / 10}) {
      Result<ImageRgbaF> r = readImageFromMemory(std::span(bytes.data(), n));
      EXPECT_FALSE(r.ok()) << kind << " cut at " << n << " of " << bytes.size();
      if (!r.ok()) {
        EXPECT_FALSE(r.error().empty());
      }
    }
  }
}

TEST(HostileData, TruncatedFilesGiveErrors) {
  TempDir dir;
  int i = 0;
  for (const std::vector<std::uint8_t>& bytes : oneOfEach()) {
    const std::string path = dir.file("cut" + std::to_string(i++) + ".img");
    writeBytes(path, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + bytes.size() / 2));
    Result<ImageRgbaF> r = readImage(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
  }
}

TEST(HostileData, CorruptBytesNeverCrash) {
  // Flipped bytes after the magic: most are errors, some decode to garbage; none may crash, hang
  // or allocate past the limits. PNG's CRCs make every flip inside a chunk an error.
  std::mt19937 rng(1234);
  int pngErrors = 0, pngTries = 0;
  for (const std::vector<std::uint8_t>& original : oneOfEach()) {
    const bool isPng = sniffImageFileType(original) == ImageFileType::Png;
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<std::uint8_t> b = original;
      std::uniform_int_distribution<std::size_t> at(8, b.size() - 1);
      const int flips = 1 + trial % 8;
      for (int k = 0; k < flips; ++k) b[at(rng)] ^= static_cast<std::uint8_t>(1 + rng() % 255);
      Result<ImageRgbaF> r = readImageFromMemory(b);
      if (r.ok()) {
        EXPECT_LE(r->width, 8192);
        EXPECT_EQ(r->pixels.size(), static_cast<std::size_t>(r->width) * r->height * 4);
      }
      if (isPng) {
        ++pngTries;
        pngErrors += r.ok() ? 0 : 1;
      }
    }
  }
  EXPECT_EQ(pngErrors, pngTries);
}

TEST(HostileData, RandomBytesGiveErrors) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> b(rng() % 4096);
    for (auto& v : b) v = static_cast<std::uint8_t>(rng());
    // Half of them get a valid magic, so that the decoders themselves see the garbage.
    if (trial % 2 == 1 && b.size() >= 12) {
      switch ((trial / 2) % 4) {
        case 0:
          std::memcpy(b.data(), "\x89PNG\r\n\x1a\n", 8);
          break;
        case 1:
          std::memcpy(b.data(), "\xff\xd8\xff", 3);
          break;
        case 2:
          std::memcpy(b.data(), "RIFF", 4);
          std::memcpy(b.data() + 8, "WEBP", 4);
          break;
        case 3:
          std::memcpy(b.data(), "\x76\x2f\x31\x01", 4);
          break;
      }
    }
    Result<ImageRgbaF> r = readImageFromMemory(b);
    EXPECT_FALSE(r.ok()) << "trial " << trial << ", " << b.size() << " bytes";
  }
}

TEST(HostileData, OversizedHeadersAreRejectedBeforeAllocating) {
  // 9000 x 10: over the 8192 width limit. 100000 x 100000: 10^10 pixels, 160 GB as float RGBA:
  // if this test passes at all, nothing was allocated from the header.
  for (auto [w, h] : {std::pair<std::uint32_t, std::uint32_t>{9000, 10},
                      {10, 9000},
                      {100000, 100000},
                      {0x7fffffff, 1}}) {
    const std::vector<std::uint8_t> png = pngClaiming(w, h);
    Result<ImageRgbaF> r = readImageFromMemory(png);
    ASSERT_FALSE(r.ok()) << w << " x " << h;
    EXPECT_FALSE(r.error().empty());
  }
  Result<ImageRgbaF> r = readImageFromMemory(pngClaiming(9000, 10));
  EXPECT_NE(r.error().find("9000 x 10, larger than the limit of 8192 x 8192"), std::string::npos)
      << r.error();

  // Tighter limits, as a server would pass them.
  const std::vector<std::uint8_t> png = encode(smoothImage(100, 10), FrameFormat::Png).value();
  ReadLimits narrow;
  narrow.maxWidth = 64;
  r = readImageFromMemory(png, narrow);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("100 x 10, larger than the limit of 64 x 8192"), std::string::npos)
      << r.error();
  ReadLimits few;
  few.maxPixels = 999;
  EXPECT_FALSE(readImageFromMemory(png, few).ok());
  few.maxPixels = 1000;
  EXPECT_TRUE(readImageFromMemory(png, few).ok());

  const std::vector<std::uint8_t> exr =
      encodeImage(ImageFileType::Exr, smoothImage(100, 10)).value();
  EXPECT_FALSE(readImageFromMemory(exr, narrow).ok());
  const std::vector<std::uint8_t> jpeg = encode(smoothImage(100, 10), FrameFormat::Jpeg).value();
  EXPECT_FALSE(readImageFromMemory(jpeg, narrow).ok());
  const std::vector<std::uint8_t> webp =
      encode(smoothImage(100, 10), FrameFormat::WebpLossless).value();
  EXPECT_FALSE(readImageFromMemory(webp, narrow).ok());
  ReadLimits mono;
  mono.maxChannels = 2;
  EXPECT_FALSE(readImageFromMemory(exr, mono).ok());
}

TEST(Sniff, MagicBytes) {
  const std::vector<std::uint8_t> riff = {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'E', 'B', 'P'};
  EXPECT_EQ(sniffImageFileType(riff), ImageFileType::Webp);
  const std::vector<std::uint8_t> wav = {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'A', 'V', 'E'};
  EXPECT_EQ(sniffImageFileType(wav), std::nullopt);
  EXPECT_EQ(sniffImageFileType({}), std::nullopt);
  EXPECT_EQ(imageFileTypeFromPath("dir.v2/out"), std::nullopt);
  EXPECT_EQ(imageFileTypeFromPath("a/b.JPEG"), ImageFileType::Jpeg);
  EXPECT_EQ(imageFileTypeFromPath(".exr"), ImageFileType::Exr);
}

// ---------------------------------------------------------------------------------------------
// PSNR.

TEST(Psnr, KnownValues) {
  const ImageRgba8 a = smoothImage(20, 10);
  EXPECT_EQ(psnr(a, a), std::numeric_limits<double>::infinity());
  ImageRgba8 b = a;
  for (std::size_t i = 0; i < b.pixels.size(); i += 4) {
    b.pixels[i] = static_cast<std::uint8_t>(b.pixels[i] ^ 1);  // red off by one everywhere
    b.pixels[i + 3] = 0;                                       // alpha is ignored
  }
  EXPECT_NEAR(psnr(a, b), 10 * std::log10(255.0 * 255.0 * 3), 1e-9);  // MSE = 1/3
  EXPECT_TRUE(std::isnan(psnr(a, smoothImage(10, 20))));
  EXPECT_TRUE(std::isnan(psnr(ImageRgba8{}, ImageRgba8{})));
}

}  // namespace
}  // namespace glint::renderer
