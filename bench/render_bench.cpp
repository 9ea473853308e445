// Renderer benchmark: what features and accuracy cost in frame time (docs/performance.md,
// section render-bench).
//
//   render_bench --markdown docs/performance.md [--reps N]
//   render_bench --storage-markdown docs/performance.md [--reps N]   (the layer-storage price list)
//   render_bench --ladder-markdown docs/performance.md [--reps N]    (the quality ladder's)
//
// Frame time is draw + readback (RGBA8) of the 35k-triangle sphere, median over repetitions taken
// round-robin over all variants so that bursts of load on this shared machine spread evenly.
// Every variant is also reported as a ratio to a plain Blinn-Phong shader on the same mesh,
// measured in the same run (ratios survive a noisy machine better than milliseconds).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "bench_report.h"
#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/layer_storage.h"
#include "glint/core/memory.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/renderer.h"

using namespace glint;
using namespace glint::renderer;

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

struct Variant {
  std::string name;
  std::string example;
  ViewCode view = ViewCode::Model;
  CurveCode curve = CurveCode::Exact;
  int lut = 0;
  HighlightPasses passes = HighlightPasses::Auto;
};

struct Size {
  int w, h;
  std::string label() const { return std::to_string(w) + "x" + std::to_string(h); }
};

Document sphereExample(const std::string& id) {
  Document doc = buildRecipe(*exampleRecipe(id)).value();
  doc.scene.mesh = "sphere";
  return doc;
}

RenderRequest requestFor(const Variant& v, Size s) {
  RenderRequest r;
  r.view = v.view;
  r.curve = v.curve;
  r.lutSize = v.lut > 0 ? v.lut : 256;
  r.passes = v.passes;
  r.width = s.w;
  r.height = s.h;
  r.light = glm::normalize(Vec3(0.35, 0.55, 1.0));
  return r;
}

// The price list of issue 18: for every example and storage rung (layer_storage.h), the bytes
// uploaded, the layer error bound E, the 8-bit frame's difference from the full-size Half
// layout's frame, and the frame time. Frames of 512x512 on the sphere, one light, medians of
// `reps` taken round-robin over every cell.
int storagePriceList(Renderer& renderer, const std::string& markdown, int reps) {
  struct Rung {
    std::string name;
    StorageOptions options;
  };
  // The first two rungs are the texture path (describe off: every layer that is not uniform is
  // texels); the others evaluate described layers from their parameters.
  const std::vector<Rung> rungs = {
      {"texels: full size, half", {kDefaultStorageTolerance, false, false, false}},
      {"texels: reduced + 8-bit, E <= 1 step", {kDefaultStorageTolerance, true, true, false}},
      {"described, texels full size, half", {kDefaultStorageTolerance, false, false, true}},
      {"described, texels reduced, half, E <= 1 step",
       {kDefaultStorageTolerance, true, false, true}},
      {"described, texels reduced + 8-bit, E <= 1 step (default)",
       {kDefaultStorageTolerance, true, true, true}},
      {"described, texels reduced + 8-bit, E <= 4 steps", {4.0 / 255, true, true, true}},
      {"described, texels reduced + 8-bit, E <= 16 steps", {16.0 / 255, true, true, true}},
  };
  const std::vector<std::string> ids = exampleIds();
  std::map<std::string, Document> docs;
  for (const std::string& id : ids) docs[id] = sphereExample(id);
  RenderRequest request;
  request.width = request.height = 512;
  request.light = glm::normalize(Vec3(0.35, 0.55, 1.0));
  std::map<std::string, std::vector<double>> times;
  std::map<std::string, std::vector<std::uint8_t>> frames;
  for (int rep = -1; rep < reps; ++rep)
    for (const std::string& id : ids)
      for (const Rung& rung : rungs) {
        renderer.setDocument(docs[id]);
        renderer.setLayerStorage(rung.options);
        const auto t = Clock::now();
        auto f = renderer.render(request);
        const double ms = msSince(t);
        if (!f) {
          std::fprintf(stderr, "render_bench: %s: %s\n", id.c_str(), f.error().c_str());
          return 1;
        }
        if (rep >= 0) times[id + rung.name].push_back(ms);
        if (rep == -1) frames[id + rung.name] = std::move(f->rgba8);
      }
  renderer.setLayerStorage({});

  std::ostringstream o;
  char buf[512];
  o << "## Layer storage: bytes, error and frame time per rung\n\n";
  o << "Written by `bench/render_bench.cpp`, run as `build/bench/render_bench --storage-markdown "
       "docs/performance.md` from the repository root, on "
    << bench::machineSummary() << "; GL: " << renderer.info().renderer << ", "
    << renderer.info().version
    << ". Each example on the UV sphere at 512 x 512, one light "
       "(0.35, 0.55, 1), sRGB 8-bit frames; medians of "
    << reps
    << " frames per cell (draw + readback), round-robin over all cells. A rung is the "
       "`StorageOptions` given to `chooseLayerStorage()` (layer_storage.h): *texels* rungs "
       "(`describe` off) texture every layer that is not uniform, one slice per configuration; "
       "*described* rungs evaluate each layer that has a vector description (a fill and "
       "layer-space gradients, layer_description.h) in the shader from its parameters and "
       "texture only the rest, in the slices of the configurations that need one. The columns: "
       "the layout picked for the texture, the texture's bytes, the described layers' parameter "
       "bytes, the total the renderer uploads (= `gpuMemory()`), E the texture's error bound in "
       "8-bit sRGB steps (over the layer space a lookup reads; a described layer has none: it is "
       "evaluated exactly), and the frame's difference from the first rung's frame (full-size "
       "Half texels): the largest 8-bit code difference of any channel, and the number of pixels "
       "that differ at all. A described layer differs from its texels' bilinear lookup by the "
       "reconstruction error of the texels (a radial gradient's tip, a stop's kink), which the "
       "frame difference of the described rungs shows. Before issue 18 every highlight with a "
       "textured layer took RGBA16F at full size (131072 layer bytes for one configuration, "
       "393216 for three).\n\n";
  o << "| example | rung | layout | layer bytes | parameter bytes | total bytes | E, steps | max "
       "frame difference | pixels differing | ms | ms / first rung "
       "|\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& id : ids) {
    const Highlight& h = docs[id].highlight;
    const std::vector<std::uint8_t>& reference = frames[id + rungs[0].name];
    const double before = bench::median(times[id + rungs[0].name]);
    for (const Rung& rung : rungs) {
      const LayerStorage st = chooseLayerStorage(h, rung.options);
      const GpuMemoryReport m = gpuMemory(h, st);
      const std::vector<std::uint8_t>& frame = frames[id + rung.name];
      int worst = 0;
      long differing = 0;
      for (std::size_t i = 0; i + 3 < frame.size(); i += 4) {
        int d = 0;
        for (std::size_t c = 0; c < 3; ++c)
          d = std::max(d, std::abs(int(frame[i + c]) - int(reference[i + c])));
        worst = std::max(worst, d);
        differing += d > 0;
      }
      const double ms = bench::median(times[id + rung.name]);
      std::string layout = toString(st.channels);
      if (st.channels != LayerChannels::None)
        layout += std::string(", ") + (st.precision == TexelPrecision::Half ? "half" : "8-bit") +
                  ", " + std::to_string(st.width) + " x " + std::to_string(st.height) + " x " +
                  std::to_string(st.sliceCount());
      std::snprintf(
          buf, sizeof buf,
          "| %s | %s | %s | %zu | %zu | %zu (%.1f KiB) | %.2f | %d | %ld | %.2f | %.2f |\n",
          id.c_str(), rung.name.c_str(), layout.c_str(), m.layerBytes, m.parameterBytes,
          m.totalBytes(), static_cast<double>(m.totalBytes()) / 1024.0, storageError(h, st) * 255,
          worst, differing, ms, ms / before);
      o << buf;
    }
  }
  // The noise: rungs that chose the same layout draw the same work.
  double spread = 1;
  for (const std::string& id : ids)
    for (const Rung& a : rungs)
      for (const Rung& b : rungs) {
        const Highlight& h = docs[id].highlight;
        if (chooseLayerStorage(h, a.options) != chooseLayerStorage(h, b.options)) continue;
        spread =
            std::max(spread, bench::median(times[id + a.name]) / bench::median(times[id + b.name]));
      }
  std::snprintf(buf, sizeof buf,
                "\nRungs of one example that chose the same layout draw the same work; their "
                "medians differ by up to %.2fx here, the noise of this shared machine, so "
                "frame-time differences below that are not the layout's. The bytes matter where "
                "GPU memory and upload bandwidth do (a paint op re-uploads the slices it "
                "changed).\n",
                spread);
  o << buf;
  std::printf("%s", o.str().c_str());
  if (!markdown.empty() && !bench::writeSection(markdown, "storage-bench", o.str())) {
    std::fprintf(stderr, "render_bench: cannot write %s\n", markdown.c_str());
    return 1;
  }
  return 0;
}

/// The side of rung `divisor` of the frame service's quality ladder (server/frame_service.h's
/// ladderSide: divided, rounded up).
int ladderSide(int side, int divisor) {
  return (side + divisor - 1) / divisor;
}

/// `small` scaled up to w x h, bilinear between pixel centres (edges clamped): what a browser's
/// smoothed drawImage does at least (its "high" quality filters at least as well).
ImageRgba8 upscaleBilinear(const ImageRgba8& small, int w, int h) {
  ImageRgba8 out{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h * 4)};
  const double sx = static_cast<double>(small.width) / w,
               sy = static_cast<double>(small.height) / h;
  auto at = [&](int x, int y, int c) {
    x = std::clamp(x, 0, small.width - 1);
    y = std::clamp(y, 0, small.height - 1);
    return static_cast<double>(
        small.pixels[(static_cast<std::size_t>(y) * small.width + x) * 4 + c]);
  };
  for (int y = 0; y < h; ++y) {
    const double fy = (y + 0.5) * sy - 0.5;
    const int y0 = static_cast<int>(std::floor(fy));
    const double ty = fy - y0;
    for (int x = 0; x < w; ++x) {
      const double fx = (x + 0.5) * sx - 0.5;
      const int x0 = static_cast<int>(std::floor(fx));
      const double tx = fx - x0;
      for (int c = 0; c < 4; ++c) {
        const double v = (at(x0, y0, c) * (1 - tx) + at(x0 + 1, y0, c) * tx) * (1 - ty) +
                         (at(x0, y0 + 1, c) * (1 - tx) + at(x0 + 1, y0 + 1, c) * tx) * ty;
        out.pixels[(static_cast<std::size_t>(y) * w + x) * 4 + c] =
            static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    }
  }
  return out;
}

// The quality ladder's price list (issue 18, server/frame_service.h): for each rung of each
// size, what a moving frame costs the server (draw + readback, the encode), the browser (the
// decode, by libwebp here) and how far the page's upscaled picture is from the full-size one.
/// The 1-minute load average (/proc/loadavg), as text; "?" where it cannot be read.
std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string first;
  return in >> first ? first : std::string("?");
}

int ladderPriceList(Renderer& renderer, const std::string& markdown, int reps) {
  const std::string loadBefore = loadAverage();
  const Document doc = sphereExample("fig7-trefoil");
  renderer.setDocument(doc);
  const std::vector<Size> sizes = {{512, 512}, {1280, 1024}};
  const EncodeOptions webp{FrameFormat::WebpLossy, 75, 0};  // FrameOptions' moving frames
  const EncodeOptions jpeg{FrameFormat::Jpeg, 75, 0};
  struct Cell {
    std::vector<double> render, webpEncode, webpDecode, jpegEncode;
    std::size_t webpBytes = 0, jpegBytes = 0;
    double psnrRaw = 0, psnrWebp = 0;
  };
  std::map<std::string, Cell> cells;
  std::map<std::string, ImageRgba8> full;
  auto key = [](Size s, int d) { return s.label() + "/" + std::to_string(d); };
  for (int rep = -1; rep < reps; ++rep)
    for (const Size& s : sizes)
      for (int d = 1; d <= 4; ++d) {
        RenderRequest request = requestFor({"", "fig7-trefoil"}, s);
        request.width = ladderSide(s.w, d);
        request.height = ladderSide(s.h, d);
        auto t = Clock::now();
        auto f = renderer.render(request);
        const double renderMs = msSince(t);
        if (!f) {
          std::fprintf(stderr, "render_bench: %s\n", f.error().c_str());
          return 1;
        }
        const ImageRgba8 image{f->width, f->height, std::move(f->rgba8)};
        t = Clock::now();
        auto webpBytes = encodeFrame(image, webp);
        const double webpMs = msSince(t);
        t = Clock::now();
        auto jpegBytes = encodeFrame(image, jpeg);
        const double jpegMs = msSince(t);
        if (!webpBytes || !jpegBytes) {
          std::fprintf(stderr, "render_bench: an encode failed\n");
          return 1;
        }
        t = Clock::now();
        auto decoded = decodeWebp(webpBytes.value());
        const double decodeMs = msSince(t);
        if (!decoded) {
          std::fprintf(stderr, "render_bench: %s\n", decoded.error().c_str());
          return 1;
        }
        Cell& c = cells[key(s, d)];
        if (rep == -1) {
          if (d == 1) full[s.label()] = image;
          c.webpBytes = webpBytes->size();
          c.jpegBytes = jpegBytes->size();
          const ImageRgba8& reference = full[s.label()];
          c.psnrRaw = d == 1 ? INFINITY : psnr(upscaleBilinear(image, s.w, s.h), reference);
          c.psnrWebp = psnr(d == 1 ? decoded.value() : upscaleBilinear(decoded.value(), s.w, s.h),
                            reference);
          continue;
        }
        c.render.push_back(renderMs);
        c.webpEncode.push_back(webpMs);
        c.webpDecode.push_back(decodeMs);
        c.jpegEncode.push_back(jpegMs);
      }

  std::ostringstream o;
  char buf[512];
  o << "## The quality ladder: a moving frame's cost and picture per rung\n\n";
  o << "Written by `bench/render_bench.cpp`, run as `build/bench/render_bench --ladder-markdown "
       "docs/performance.md` from the repository root, on "
    << bench::machineSummary() << "; GL: " << renderer.info().renderer << ", "
    << renderer.info().version
    << ". The paper's Figure 7 (three configurations) on the UV sphere, light (0.35, 0.55, 1), "
       "drawn at each rung of the frame service's ladder (server/frame_service.h: each side "
       "divided by the rung and rounded up); medians of "
    << reps
    << " frames per cell, round-robin over all cells. *render*: draw + readback (sRGB 8-bit); "
       "*WebP*: the moving frames' encode (lossy q75, method 0, FrameOptions' defaults) and its "
       "decode by libwebp's own decoder in C++ (`decodeWebp`, one thread: the browser's decoder "
       "is libwebp too, and the browser bench measures the page's whole path); *JPEG*: the "
       "studio's default stream, q75 (OpenImageIO, libjpeg). *PSNR* of the frame scaled up to "
       "the full size (bilinear between pixel centres, as a smoothed drawImage does at least) "
       "against the full-size render: of the render itself (what the rung loses), and of the "
       "decoded WebP (what the page shows). 1-minute load average "
    << loadBefore << " at the start and " << loadAverage()
    << " at the end (the machine is shared: compare the rungs of one run).\n\n";
  o << "| size | rung | frame | render ms | WebP encode ms | WebP decode ms | render + encode + "
       "decode ms | of full | JPEG encode ms | WebP bytes | JPEG bytes | PSNR, rung dB | PSNR, "
       "WebP shown dB |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Size& s : sizes) {
    const Cell& f = cells[key(s, 1)];
    const double fullTotal =
        bench::median(f.render) + bench::median(f.webpEncode) + bench::median(f.webpDecode);
    for (int d = 1; d <= 4; ++d) {
      const Cell& c = cells[key(s, d)];
      const double total =
          bench::median(c.render) + bench::median(c.webpEncode) + bench::median(c.webpDecode);
      const std::string rung = d == 1 ? "full" : "1/" + std::to_string(d);
      std::string psnrRaw = "exact";
      if (d > 1) {
        std::snprintf(buf, sizeof buf, "%.1f", c.psnrRaw);
        psnrRaw = buf;
      }
      std::snprintf(
          buf, sizeof buf,
          "| %s | %s | %dx%d | %.2f | %.2f | %.2f | %.2f | %.0f%% | %.2f | %zu | %zu | %s | "
          "%.1f |\n",
          s.label().c_str(), rung.c_str(), ladderSide(s.w, d), ladderSide(s.h, d),
          bench::median(c.render), bench::median(c.webpEncode), bench::median(c.webpDecode), total,
          100 * total / fullTotal, bench::median(c.jpegEncode), c.webpBytes, c.jpegBytes,
          psnrRaw.c_str(), c.psnrWebp);
      o << buf;
    }
  }
  o << "\n";
  for (const Size& s : sizes) {
    auto totalAt = [&](int d) {
      const Cell& c = cells[key(s, d)];
      return bench::median(c.render) + bench::median(c.webpEncode) + bench::median(c.webpDecode);
    };
    auto firstWithin = [&](double ms) {
      for (int d = 1; d <= 4; ++d)
        if (totalAt(d) <= ms) return d == 1 ? std::string("full size") : "1/" + std::to_string(d);
      return std::string("no rung");
    };
    std::snprintf(buf, sizeof buf,
                  "- %s: the first rung whose render + encode + decode fits 16.7 ms (60 "
                  "frames/s) is %s here, 33.3 ms (30 frames/s): %s; 1/4 of each side (1/16 of the "
                  "pixels) costs %.0f%% of the full frame, since a draw's fixed part (the mesh's "
                  "35k triangles, the passes' set-up, the readback's) does not shrink.\n",
                  s.label().c_str(), firstWithin(16.7).c_str(), firstWithin(33.3).c_str(),
                  100 * totalAt(4) / totalAt(1));
    o << buf;
  }
  std::printf("%s", o.str().c_str());
  if (!markdown.empty() && !bench::writeSection(markdown, "ladder-bench", o.str())) {
    std::fprintf(stderr, "render_bench: cannot write %s\n", markdown.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string markdown, storageMarkdown, ladderMarkdown;
  int reps = 21;
  int runs = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--markdown" && i + 1 < argc)
      markdown = argv[++i];
    else if (a == "--storage-markdown" && i + 1 < argc)
      storageMarkdown = argv[++i];
    else if (a == "--ladder-markdown" && i + 1 < argc)
      ladderMarkdown = argv[++i];
    else if (a == "--reps" && i + 1 < argc)
      reps = std::max(3, std::atoi(argv[++i]));
    else if (a == "--runs" && i + 1 < argc)
      runs = std::clamp(std::atoi(argv[++i]), 1, 10);
    else {
      std::fprintf(stderr,
                   "usage: render_bench [--markdown FILE | --storage-markdown FILE | "
                   "--ladder-markdown FILE] [--reps N] [--runs N]\n");
      return 2;
    }
  }
  auto created = Renderer::create();
  if (!created) {
    std::fprintf(stderr, "render_bench: %s\n", created.error().c_str());
    return 1;
  }
  Renderer& renderer = *created.value();
  const GlInfo info = renderer.info();
  if (!storageMarkdown.empty()) return storagePriceList(renderer, storageMarkdown, reps);
  if (!ladderMarkdown.empty()) return ladderPriceList(renderer, ladderMarkdown, reps);

  const std::vector<Variant> variants = {
      {"Blinn-Phong baseline", "default", ViewCode::Baseline},
      {"1 configuration, polar, exact", "default"},
      {"3 configurations, polar, exact", "fig7-trefoil"},
      {"3 configurations, Cartesian, exact", "fig10-colours"},
      {"3 configurations, polar, LUT K = 64", "fig7-trefoil", ViewCode::Model, CurveCode::Lut, 64},
      {"3 configurations, polar, LUT K = 256", "fig7-trefoil", ViewCode::Model, CurveCode::Lut,
       256},
      {"3 configurations, polar, LUT K = 1024", "fig7-trefoil", ViewCode::Model, CurveCode::Lut,
       1024},
      {"1 configuration, polar, exact, one pass", "default", ViewCode::Model, CurveCode::Exact, 0,
       HighlightPasses::Single},
      {"3 configurations, polar, exact, one pass", "fig7-trefoil", ViewCode::Model,
       CurveCode::Exact, 0, HighlightPasses::Single},
      {"3 configurations, polar, exact, masked over the whole frame", "fig7-trefoil",
       ViewCode::Model, CurveCode::Exact, 0, HighlightPasses::MaskedFullFrame},
  };
  const bool masked = info.software && info.stencilExport;  // what HighlightPasses::Auto draws
  const std::vector<Size> sizes = {{256, 256}, {512, 512}, {1280, 1024}};
  std::map<std::string, Document> docs;
  for (const Variant& v : variants)
    if (!docs.count(v.example)) docs[v.example] = sphereExample(v.example);

  // times[size][variant]
  std::map<std::string, std::map<std::string, std::vector<double>>> times;
  std::map<std::string, std::vector<double>> endToEnd, encodeOnly;
  const EncodeOptions streaming{FrameFormat::WebpLossy, 75, 0};
  // Each run measures every cell afresh; the tables show the last run, the targets every run's
  // ratio (issue 18 asks for its targets in three runs in a row).
  std::vector<std::pair<double, double>> runRatios;  // (512x512, 1280x1024) of each run
  for (int run = 0; run < runs; ++run) {
    times.clear();
    endToEnd.clear();
    encodeOnly.clear();
    for (int rep = -1; rep < reps; ++rep) {  // rep -1 warms up (shader compilation, JIT)
      for (const Size& s : sizes)
        for (const Variant& v : variants) {
          renderer.setDocument(docs[v.example]);
          const auto t = Clock::now();
          auto f = renderer.render(requestFor(v, s));
          const double ms = msSince(t);
          if (!f) {
            std::fprintf(stderr, "render_bench: %s: %s\n", v.name.c_str(), f.error().c_str());
            return 1;
          }
          if (rep >= 0) times[s.label()][v.name].push_back(ms);
          if (v.name == "3 configurations, polar, exact" && s.w >= 512) {
            ImageRgba8 image{f->width, f->height, std::move(f->rgba8)};
            const auto e = Clock::now();
            auto bytes = encodeFrame(image, streaming);
            const double encodeMs = msSince(e);
            if (rep >= 0 && bytes) {
              endToEnd[s.label()].push_back(ms + encodeMs);
              encodeOnly[s.label()].push_back(encodeMs);
            }
          }
        }
    }
    auto ratioAt = [&](const char* size) {
      return bench::median(times[size]["3 configurations, polar, exact"]) /
             bench::median(times[size]["Blinn-Phong baseline"]);
    };
    runRatios.emplace_back(ratioAt("512x512"), ratioAt("1280x1024"));
  }

  // LUT accuracy: d(theta) against the exact curve, and shaded pixels (linear float) against the
  // exact variant's pixels, for the fig7 document at 512x512.
  struct LutRow {
    int k;
    double curveMax, curveRms, pixelMax, pixelRms;
  };
  std::vector<LutRow> lutRows;
  {
    const Document& doc = docs["fig7-trefoil"];
    renderer.setDocument(doc);
    RenderRequest exactReq = requestFor(variants[2], {512, 512});
    exactReq.srgb8 = false;
    auto exactFrame = renderer.render(exactReq);
    const HighlightEvaluator exact(doc.highlight);
    for (int k : {64, 256, 1024}) {
      const HighlightEvaluator lut(doc.highlight, EvaluatorOptions{k});
      LutRow row{k, 0, 0, 0, 0};
      double sum = 0;
      int n = 0;
      for (Vec3 light : {Vec3(0, 0, 1), Vec3(1, 0, 0.2), Vec3(0, 1, 1), Vec3(0.5, 0.5, 0.7)})
        for (int i = 0; i < 4096; ++i) {
          const double theta = kTwoPi * (i + 0.37) / 4096;
          const Vec2 p(1e-3 * std::cos(theta), 1e-3 * std::sin(theta));
          const double e = std::abs(exact.sampleOnPlane(light, p).curveRadius -
                                    lut.sampleOnPlane(light, p).curveRadius);
          row.curveMax = std::max(row.curveMax, e);
          sum += e * e;
          ++n;
        }
      row.curveRms = std::sqrt(sum / n);
      RenderRequest lutReq = exactReq;
      lutReq.curve = CurveCode::Lut;
      lutReq.lutSize = k;
      auto lutFrame = renderer.render(lutReq);
      if (exactFrame && lutFrame) {
        double psum = 0;
        std::size_t count = 0;
        for (std::size_t i = 0; i < exactFrame->rgbaF.size(); ++i) {
          if (i % 4 == 3) continue;
          const double e = std::abs(exactFrame->rgbaF[i] - lutFrame->rgbaF[i]);
          row.pixelMax = std::max(row.pixelMax, e);
          psum += e * e;
          ++count;
        }
        row.pixelRms = std::sqrt(psum / static_cast<double>(count));
      }
      lutRows.push_back(row);
    }
  }

  std::ostringstream o;
  char buf[256];
  o << "## Renderer: frame time per feature, LUT accuracy, end to end\n\n";
  o << "Written by `bench/render_bench.cpp`, run as `cmake --build build --target "
       "bench-render` (`render_bench --reps "
    << reps << " --runs " << runs << "`) from the repository root, on " << bench::machineSummary()
    << "; GL: " << info.renderer << ", " << info.version << " (" << info.platform
    << "). Medians of " << reps << " frames per cell, taken round-robin over all cells; " << runs
    << (runs == 1 ? " run" : " runs, one after the other, each measuring every cell afresh")
    << " (the tables are the last run's, the targets give every run's ratio). Frame = draw + "
       "readback (RGBA8) of "
       "the 35k-triangle UV sphere filling the frame, one light. The model view is drawn as the "
       "renderer draws it by default (renderer.h, `HighlightPasses::Auto`), which on this "
       "renderer is "
    << (masked ? "**masked**: a cheap prepass writes the diffuse term and marks in the stencil "
                 "buffer where the highlight may be non-zero, and the full shader runs only there"
               : "**one pass**")
    << (masked ? ", scissored to the bounding box of the marked pixels (read back from the "
                 "stencil between the passes)"
               : "")
    << "; the rows marked *one pass* force a single pass of the full shader, *masked over the "
       "whole frame* the second pass without the box (the same pixels: render tests check "
       "it).\n\n";
  o << "| variant |";
  for (const Size& s : sizes) o << " " << s.label() << " ms | ratio |";
  o << "\n|---|";
  for (std::size_t i = 0; i < sizes.size(); ++i) o << "---:|---:|";
  o << "\n";
  for (const Variant& v : variants) {
    o << "| " << v.name << " |";
    for (const Size& s : sizes) {
      const double t = bench::median(times[s.label()][v.name]);
      const double base = bench::median(times[s.label()]["Blinn-Phong baseline"]);
      std::snprintf(buf, sizeof buf, " %.2f | %.2fx |", t, t / base);
      o << buf;
    }
    o << "\n";
  }
  const double ratio1280 = bench::median(times["1280x1024"]["3 configurations, polar, exact"]) /
                           bench::median(times["1280x1024"]["Blinn-Phong baseline"]);
  const double e2e512 = bench::median(endToEnd["512x512"]);
  const double e2e1280 = bench::median(endToEnd["1280x1024"]);
  o << "\n### Targets\n\n| target | measured | verdict |\n|---|---:|---|\n";
  std::snprintf(buf, sizeof buf,
                "| three-configuration polar highlight <= 1.5x the baseline at 1280x1024 | %.2fx | "
                "%s |\n",
                ratio1280, ratio1280 <= 1.5 ? "met" : "NOT met");
  o << buf;
  for (int at = 0; at < 2; ++at) {
    std::string measured;
    int met = 0;
    for (const auto& [r512, r1280] : runRatios) {
      const double ratio = at == 0 ? r512 : r1280;
      std::snprintf(buf, sizeof buf, "%s%.2fx", measured.empty() ? "" : ", ", ratio);
      measured += buf;
      met += ratio <= 1.2;
    }
    std::snprintf(buf, sizeof buf,
                  "| issue 18: the same <= 1.2x the baseline at %s, in each of %zu runs | %s | "
                  "%s |\n",
                  at == 0 ? "512x512" : "1280x1024", runRatios.size(), measured.c_str(),
                  met == static_cast<int>(runRatios.size())
                      ? "met"
                      : ("NOT met in " + std::to_string(runRatios.size() - met) + " runs").c_str());
    o << buf;
  }
  std::snprintf(buf, sizeof buf,
                "| 512x512 frame, three configurations, rendered, read back and encoded (WebP q75 "
                "method 0) <= 20 ms | %.1f ms (encode %.1f ms) | %s |\n",
                e2e512, bench::median(encodeOnly["512x512"]), e2e512 <= 20 ? "met" : "NOT met");
  o << buf;
  std::snprintf(buf, sizeof buf,
                "| 1280x1024 frame, the same <= 45 ms | %.1f ms (encode %.1f ms) | %s |\n", e2e1280,
                bench::median(encodeOnly["1280x1024"]), e2e1280 <= 45 ? "met" : "NOT met");
  o << buf;
  o << "\n### LUT accuracy against time\n\n"
       "The LUT variant reads d(theta) from K samples per configuration (linear interpolation) "
       "instead of evaluating the Hermite. Error of the blended d(theta) against the exact curve "
       "(4 lights x 4096 angles, plane units), and of the shaded 512x512 linear pixels against the "
       "exact variant's:\n\n"
       "| K | d(theta) max | d(theta) RMS | pixel max | pixel RMS | 512x512 ms | 1280x1024 ms |\n"
       "|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const LutRow& r : lutRows) {
    const std::string name = "3 configurations, polar, LUT K = " + std::to_string(r.k);
    std::snprintf(buf, sizeof buf, "| %d | %.2e | %.2e | %.2e | %.2e | %.2f | %.2f |\n", r.k,
                  r.curveMax, r.curveRms, r.pixelMax, r.pixelRms,
                  bench::median(times["512x512"][name]), bench::median(times["1280x1024"][name]));
    o << buf;
  }
  std::snprintf(buf, sizeof buf, "| exact | 0 | 0 | 0 | 0 | %.2f | %.2f |\n",
                bench::median(times["512x512"]["3 configurations, polar, exact"]),
                bench::median(times["1280x1024"]["3 configurations, polar, exact"]));
  o << buf;
  const auto at1280 = [&](const char* name) { return bench::median(times["1280x1024"][name]); };
  std::snprintf(buf, sizeof buf,
                "\n### Reading these numbers\n\n"
                "- **One pass or masked.** At 1280x1024 three configurations take %.2f ms in one "
                "pass and %.2f ms %s; one configuration %.2f and %.2f ms. ",
                at1280("3 configurations, polar, exact, one pass"),
                at1280("3 configurations, polar, exact"), masked ? "masked" : "by default",
                at1280("1 configuration, polar, exact, one pass"),
                at1280("1 configuration, polar, exact"));
  o << buf;
  std::snprintf(
      buf, sizeof buf,
      "The masked view's second pass, scissored to the marked pixels' box: %.2f ms "
      "against %.2f over the whole frame at 512x512, %.2f against %.2f at 1280x1024. ",
      bench::median(times["512x512"]["3 configurations, polar, exact"]),
      bench::median(
          times["512x512"]["3 configurations, polar, exact, masked over the whole frame"]),
      at1280("3 configurations, polar, exact"),
      at1280("3 configurations, polar, exact, masked over the whole frame"));
  o << buf;
  o << "llvmpipe runs a fragment shader on a block of pixels at once and executes both sides of "
       "every branch under a mask, so in one pass the shader's early outs (light below the "
       "horizon, view outside every curve) save nothing: every pixel pays for the plane frame, "
       "the blend, the angle and the curve and layer reads of every configuration. It does skip "
       "a block whose pixels all fail the stencil test before shading, and that is what the "
       "masked view uses: the prepass costs a second pass over the mesh and a shader cheaper than "
       "the baseline's, and the full shader then runs only on blocks near the highlight. A "
       "`discard` of those pixels does not do it (an ablation in the session that made the masked "
       "view: 6% less time for three configurations, 20% more for one), because llvmpipe "
       "skips a block only when its pixels fail the tests before the shader runs. The second "
       "pass over the mesh costs mostly its triangles (binning and rasterising 35k triangles "
       "that a scissor rejects before either: with the scissor reduced to an empty corner the "
       "pass costs about 1.3 ms at 512x512), so the renderer reads the prepass's stencil back "
       "and scissors the second pass to the box of the marked pixels, which outside the "
       "highlight changes nothing. A GPU skips the early outs "
       "per warp and needs no "
       "prepass, so `Auto` draws one pass there; this page has no GPU measurement yet (no machine "
       "with one was lent to the sessions that wrote it).\n"
       "- **What was fixed on the way.** The read-back buffer of a 1280x1024 frame is above "
       "glibc's mmap threshold, so each frame was a fresh mapping the kernel zero-filled page by "
       "page (perf: a third of the frame); raising M_MMAP_THRESHOLD took the baseline from 59 to "
       "13 ms. Six texelFetch calls of an RGB32F curve texture became one vec4 read per "
       "configuration from a storage buffer. Declaring a storage buffer in a shader that does "
       "not use it cost the baseline 8 ms, so the baseline and G-buffer variants compile none of "
       "the highlight code.\n"
       "- **The LUT buys nothing on this renderer.** The exact curve already reads one vec4 per "
       "configuration and evaluates a cubic; the LUT reads one vec2 and interpolates, at the "
       "same time, and K = 64 shows a visible pixel error (max above). Keep the exact curve; the "
       "LUT stays as a measured knob for hardware where reads are cheaper than arithmetic.\n";
  std::printf("%s", o.str().c_str());
  if (!markdown.empty() && !bench::writeSection(markdown, "render-bench", o.str())) {
    std::fprintf(stderr, "render_bench: cannot write %s\n", markdown.c_str());
    return 1;
  }
  return 0;
}
