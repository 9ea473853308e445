#include "glint/renderer/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace glint::renderer {

namespace {

// d in [0, 1] to the ramp black -> red -> yellow -> white, saturating at d = 1/4.
void heatColour(double d, std::uint8_t* out) {
  const double t = std::clamp(d * 4.0, 0.0, 1.0) * 3.0;  // 0..3: three legs of the ramp
  const auto level = [](double x) {
    return static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(x, 0.0, 1.0)));
  };
  out[0] = level(t);
  out[1] = level(t - 1.0);
  out[2] = level(t - 2.0);
  out[3] = 255;
}

}  // namespace

PictureDifference differenceOf(ImageRgba8 a, ImageRgba8 b) {
  PictureDifference d;
  const std::size_t pixels = static_cast<std::size_t>(a.width) * a.height;
  d.heat = ImageRgba8{a.width, a.height, std::vector<std::uint8_t>(pixels * 4)};
  double sum = 0;
  for (std::size_t i = 0; i < pixels; ++i) {
    int largest = 0;
    for (int c = 0; c < 3; ++c)
      largest = std::max(largest, std::abs(int(a.pixels[i * 4 + c]) - int(b.pixels[i * 4 + c])));
    const double v = largest / 255.0;
    sum += v;
    d.maxDifference = std::max(d.maxDifference, v);
    d.changedPixels += largest > 1;
    heatColour(v, &d.heat.pixels[i * 4]);
  }
  d.meanDifference = pixels > 0 ? sum / static_cast<double>(pixels) : 0;
  d.a = std::move(a);
  d.b = std::move(b);
  return d;
}

Result<PictureDifference> comparePictures(Renderer& renderer, const Document& a, const Document& b,
                                          const RenderRequest& request) {
  RenderRequest r = request;
  r.srgb8 = true;
  ImageRgba8 pictures[2];
  const Document* docs[2] = {&a, &b};
  for (int k = 0; k < 2; ++k) {
    if (Result<bool> set = renderer.setDocument(*docs[k]); !set) return set.problems();
    Result<Frame> f = renderer.render(r);
    if (!f) return f.problems();
    pictures[k] = ImageRgba8{f->width, f->height, std::move(f->rgba8)};
  }
  return differenceOf(std::move(pictures[0]), std::move(pictures[1]));
}

ImageRgba8 compareImage(const PictureDifference& d, CompareLayout layout, double wipe) {
  const int w = d.a.width, h = d.a.height;
  const auto row = [&](const ImageRgba8& image, int y) {
    return image.pixels.begin() + static_cast<std::ptrdiff_t>(y) * w * 4;
  };
  switch (layout) {
    case CompareLayout::Heat:
      return d.heat;
    case CompareLayout::Side: {
      ImageRgba8 out{3 * w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(3) * w * h * 4)};
      for (int y = 0; y < h; ++y) {
        auto dst = out.pixels.begin() + static_cast<std::ptrdiff_t>(y) * 3 * w * 4;
        dst = std::copy(row(d.a, y), row(d.a, y) + w * 4, dst);
        dst = std::copy(row(d.b, y), row(d.b, y) + w * 4, dst);
        std::copy(row(d.heat, y), row(d.heat, y) + w * 4, dst);
      }
      return out;
    }
    case CompareLayout::Wipe: {
      ImageRgba8 out = d.b;
      const int line = std::clamp(static_cast<int>(std::lround(wipe * w)), 0, w);
      for (int y = 0; y < h; ++y) {
        std::copy(row(d.a, y), row(d.a, y) + line * 4,
                  out.pixels.begin() + static_cast<std::ptrdiff_t>(y) * w * 4);
        if (line > 0 && line <= w)
          std::fill_n(out.pixels.begin() + (static_cast<std::ptrdiff_t>(y) * w + line - 1) * 4, 4,
                      std::uint8_t{255});
      }
      return out;
    }
  }
  return d.heat;
}

}  // namespace glint::renderer
