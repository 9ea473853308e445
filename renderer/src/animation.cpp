#include "glint/renderer/animation.h"

#include <memory>
#include <string>

#include <webp/demux.h>
#include <webp/encode.h>
#include <webp/mux.h>

namespace glint::renderer {

namespace {

struct EncoderDeleter {
  void operator()(WebPAnimEncoder* e) const { WebPAnimEncoderDelete(e); }
};
struct DecoderDeleter {
  void operator()(WebPAnimDecoder* d) const { WebPAnimDecoderDelete(d); }
};

// A WebPPicture that frees itself.
struct Picture {
  WebPPicture p;
  Picture() { WebPPictureInit(&p); }
  ~Picture() { WebPPictureFree(&p); }
  Picture(const Picture&) = delete;
  Picture& operator=(const Picture&) = delete;
};

}  // namespace

Result<std::vector<std::uint8_t>> encodeAnimatedWebp(std::span<const ImageRgba8> frames,
                                                     const AnimationOptions& options) {
  if (frames.empty()) return Problem{"/frames", "needs at least one frame"};
  const int w = frames[0].width, h = frames[0].height;
  if (w < 1 || h < 1 || w > WEBP_MAX_DIMENSION || h > WEBP_MAX_DIMENSION)
    return Problem{"/frames/0", "must be between 1x1 and 16383x16383 pixels"};
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].width != w || frames[i].height != h ||
        frames[i].pixels.size() != static_cast<std::size_t>(w) * h * 4)
      return Problem{
          "/frames/" + std::to_string(i),
          "must be " + std::to_string(w) + "x" + std::to_string(h) + " RGBA like the first"};
  if (options.frameMs < 1 || options.frameMs > 65535)
    return Problem{"/frameMs", "must be between 1 and 65535"};
  if (!(options.quality >= 0 && options.quality <= 100))
    return Problem{"/quality", "must be between 0 and 100"};
  if (options.webpMethod < 0 || options.webpMethod > 6)
    return Problem{"/webpMethod", "must be between 0 and 6"};

  WebPAnimEncoderOptions animOptions;
  if (!WebPAnimEncoderOptionsInit(&animOptions)) return Problem{"", "libwebp: version mismatch"};
  animOptions.anim_params.loop_count = 0;
  std::unique_ptr<WebPAnimEncoder, EncoderDeleter> encoder(WebPAnimEncoderNew(w, h, &animOptions));
  if (!encoder) return Problem{"", "libwebp: cannot start an animation"};
  WebPConfig config;
  if (!WebPConfigInit(&config)) return Problem{"", "libwebp: version mismatch"};
  config.quality = options.quality;
  config.method = options.webpMethod;
  // A second thread for the encoder's analysis: the same bytes, about a fifth less time on 2
  // cores (docs/performance.md, review renders).
  config.thread_level = 1;
  int timestamp = 0;
  for (const ImageRgba8& frame : frames) {
    Picture picture;
    picture.p.use_argb = 1;
    picture.p.width = w;
    picture.p.height = h;
    if (!WebPPictureImportRGBA(&picture.p, frame.pixels.data(), w * 4))
      return Problem{"", "libwebp: out of memory"};
    if (!WebPAnimEncoderAdd(encoder.get(), &picture.p, timestamp, &config))
      return Problem{"", std::string("libwebp: ") + WebPAnimEncoderGetError(encoder.get())};
    timestamp += options.frameMs;
  }
  // The last frame's duration: a final call without a picture at its end time.
  if (!WebPAnimEncoderAdd(encoder.get(), nullptr, timestamp, nullptr))
    return Problem{"", std::string("libwebp: ") + WebPAnimEncoderGetError(encoder.get())};
  WebPData data;
  WebPDataInit(&data);
  if (!WebPAnimEncoderAssemble(encoder.get(), &data))
    return Problem{"", std::string("libwebp: ") + WebPAnimEncoderGetError(encoder.get())};
  std::vector<std::uint8_t> out(data.bytes, data.bytes + data.size);
  WebPDataClear(&data);
  return out;
}

Result<DecodedAnimation> decodeAnimatedWebp(std::span<const std::uint8_t> bytes,
                                            const ReadLimits& limits) {
  WebPData data{bytes.data(), bytes.size()};
  WebPAnimDecoderOptions decoderOptions;
  if (!WebPAnimDecoderOptionsInit(&decoderOptions)) return Problem{"", "libwebp: version mismatch"};
  decoderOptions.color_mode = MODE_RGBA;
  decoderOptions.use_threads = 0;
  WebPBitstreamFeatures features;
  if (WebPGetFeatures(bytes.data(), bytes.size(), &features) != VP8_STATUS_OK)
    return Problem{"", "not a WebP image"};
  if (features.width > limits.maxWidth || features.height > limits.maxHeight ||
      static_cast<std::int64_t>(features.width) * features.height > limits.maxPixels)
    return Problem{"", "WebP image is " + std::to_string(features.width) + " x " +
                           std::to_string(features.height) + ", larger than the limit"};
  std::unique_ptr<WebPAnimDecoder, DecoderDeleter> decoder(
      WebPAnimDecoderNew(&data, &decoderOptions));
  if (!decoder) return Problem{"", "cannot decode the WebP animation"};
  WebPAnimInfo info;
  if (!WebPAnimDecoderGetInfo(decoder.get(), &info))
    return Problem{"", "cannot read the WebP animation's header"};
  DecodedAnimation out;
  out.loopCount = static_cast<int>(info.loop_count);
  int previous = 0;
  while (WebPAnimDecoderHasMoreFrames(decoder.get())) {
    std::uint8_t* pixels = nullptr;
    int timestamp = 0;
    if (!WebPAnimDecoderGetNext(decoder.get(), &pixels, &timestamp))
      return Problem{"", "cannot decode frame " + std::to_string(out.frames.size())};
    ImageRgba8 frame;
    frame.width = static_cast<int>(info.canvas_width);
    frame.height = static_cast<int>(info.canvas_height);
    frame.pixels.assign(pixels, pixels + static_cast<std::size_t>(frame.width) * frame.height * 4);
    out.frames.push_back(std::move(frame));
    out.durationsMs.push_back(timestamp - previous);
    previous = timestamp;
  }
  return out;
}

}  // namespace glint::renderer
