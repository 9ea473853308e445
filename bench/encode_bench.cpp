// Encode benchmark: what each frame encoder costs on a frame that looks like a Glint render, and
// what to send to the browser while the picture moves and when it rests. Renders nothing: the
// frame (a shaded sphere with a stylised, sharp-edged highlight over a dark background) is drawn
// on the CPU at 512 x 512 and 1280 x 1024, then encoded through glint::renderer::encodeFrame with
// every setting below. Writes its section of docs/performance.md (between
// <!-- BEGIN encode-bench --> and <!-- END encode-bench -->) and leaves the others alone.
//
//   encode_bench [--markdown docs/performance.md] [--command "how it was run"] [--reps 15]
//                [--quick] [--frames DIR]
//
// --quick: one repetition on a small frame (the smoke test: the harness and its writer run).
// --frames DIR: also writes the synthetic frames as PNG there (to look at them).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "bench_report.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/image.h"

#ifndef GLINT_BUILD_TYPE
#define GLINT_BUILD_TYPE ""
#endif
#ifndef GLINT_LIBWEBP_VERSION
#define GLINT_LIBWEBP_VERSION "?"
#endif
#ifndef GLINT_OIIO_VERSION
#define GLINT_OIIO_VERSION "?"
#endif

namespace {

using glint::renderer::EncodeOptions;
using glint::renderer::FrameFormat;
using glint::renderer::ImageRgba8;
using glint::renderer::ImageRgbaF;

// ---------------------------------------------------------------------------------------------
// Assumptions the conclusion rests on (stated in the document).

constexpr double kFps = 30;                // the interactive target
constexpr double kRender512Ms = 8.3;       // docs/architecture.md "Measurements the code relies on"
constexpr double kRender1280Ms = 18.9;     //   same at 1280 x 1024
constexpr double kMinMovingPsnrDb = 35.0;  // below this, blocking shows even in motion
constexpr double kRemoteMbps = 20.0;       // a remote browser's link
constexpr double kLocalMbps = 1000.0;      // a browser on the LAN or the same machine

// ---------------------------------------------------------------------------------------------
// The synthetic frame.

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
V3 operator*(V3 a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
V3 normalize(V3 a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? a * (1 / n) : V3{0, 0, 1};
}
double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Linear radiance of one sample at pixel coordinates (sx, sy).
V3 shade(double sx, double sy, int w, int h, bool textured) {
  const double cx = w * 0.5, cy = h * 0.5, radius = 0.42 * std::min(w, h);
  const double x = (sx - cx) / radius, y = (cy - sy) / radius;
  const double r2 = x * x + y * y;
  if (r2 >= 1) {
    // Dark blue-grey backdrop with a vignette, as the studio's viewport.
    const double u = sx / w - 0.5, v = sy / h - 0.5;
    const double vignette = 1 - 0.6 * (u * u + v * v);
    return V3{0.010, 0.012, 0.018} * vignette + V3{0.004, 0.004, 0.006} * (1 - sy / h);
  }
  const V3 n{x, y, std::sqrt(1 - r2)};
  const V3 light = normalize({-0.45, 0.55, 0.70});
  const V3 view{0, 0, 1};
  const V3 half = normalize(light + view);
  V3 albedo{0.50, 0.09, 0.07};
  if (textured) {
    // A painted layer: a 24 x 12 checker in longitude and latitude, +-15% of the albedo.
    const double lon = std::atan2(n.x, n.z), lat = std::asin(std::clamp(n.y, -1.0, 1.0));
    const int cell = static_cast<int>(std::floor(lon / 3.14159265358979 * 12)) +
                     static_cast<int>(std::floor(lat / 3.14159265358979 * 12));
    albedo = albedo * ((cell & 1) ? 1.15 : 0.85);
  }
  V3 c = albedo * (0.04 + 0.96 * std::max(0.0, dot(n, light)));
  // A Pacanowski-style highlight: a shape drawn in the tangent plane around the half vector
  // (polar radius r(theta) of a trefoil), with an edge about a pixel wide.
  const V3 t = normalize(cross(V3{0, 1, 0}, n));
  const V3 b = cross(n, t);
  const double hx = dot(half, t), hy = dot(half, b);
  const double d = std::sqrt(hx * hx + hy * hy);
  const double theta = std::atan2(hy, hx);
  const double shape = 0.26 * (0.62 + 0.38 * std::cos(3 * theta + 0.4));
  const double edge = 1.2 / radius;
  const double k = 1 - smoothstep(shape - edge, shape + edge, d);
  c = c * (1 - 0.95 * k) + V3{1.0, 0.93, 0.80} * (0.95 * k);
  c = c + V3{1, 1, 1} * (0.06 * std::pow(std::max(0.0, dot(n, half)), 60));
  return c;
}

// 2 x 2 samples per pixel (the renderer's MSAA), sRGB-encoded like a GL readback.
ImageRgba8 syntheticFrame(int w, int h, bool textured = false) {
  ImageRgbaF linear{w, h, std::vector<float>(static_cast<std::size_t>(w) * h * 4)};
  constexpr double kOffsets[4][2] = {
      {0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}};
  for (int py = 0; py < h; ++py) {
    for (int px = 0; px < w; ++px) {
      V3 sum;
      for (const auto& o : kOffsets) sum = sum + shade(px + o[0], py + o[1], w, h, textured);
      float* p = &linear.pixels[(static_cast<std::size_t>(py) * w + px) * 4];
      p[0] = static_cast<float>(sum.x / 4);
      p[1] = static_cast<float>(sum.y / 4);
      p[2] = static_cast<float>(sum.z / 4);
      p[3] = 1;
    }
  }
  return glint::renderer::toSrgb8(linear);
}

// ---------------------------------------------------------------------------------------------
// Cells.

struct Cell {
  std::string encoder;   // "WebP lossy", ...
  std::string settings;  // "q75, method 4"
  EncodeOptions options;
  bool lossless = false;
};

std::vector<Cell> cells() {
  std::vector<Cell> out;
  for (int q : {50, 75, 90})
    for (int m : {0, 2, 4}) {
      EncodeOptions o;
      o.format = FrameFormat::WebpLossy;
      o.quality = static_cast<float>(q);
      o.webpMethod = m;
      out.push_back({"WebP lossy", "q" + std::to_string(q) + ", method " + std::to_string(m), o});
    }
  for (int level : {0, 6}) {
    EncodeOptions o;
    o.format = FrameFormat::WebpLossless;
    o.losslessLevel = level;
    out.push_back({"WebP lossless", "level " + std::to_string(level), o, true});
  }
  for (int q : {75, 90}) {
    EncodeOptions o;
    o.format = FrameFormat::Jpeg;
    o.quality = static_cast<float>(q);
    out.push_back({"JPEG (OpenImageIO)", "q" + std::to_string(q), o});
  }
  for (int level : {1, 6}) {
    EncodeOptions o;
    o.format = FrameFormat::Png;
    o.losslessLevel = level;
    out.push_back({"PNG (OpenImageIO)", "zlib level " + std::to_string(level), o, true});
  }
  return out;
}

struct Frame {
  std::string name;  // "512 x 512"
  ImageRgba8 image;
  double renderMs = 0;
};

struct Measure {
  std::vector<double> wallMs;
  std::vector<double> cpuMs;
  std::size_t bytes = 0;
  double psnr = 0;  // +inf when exact
  double wall() const { return glint::bench::median(wallMs); }
  double cpu() const { return glint::bench::median(cpuMs); }
};

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string oneMinute;
  in >> oneMinute;
  return oneMinute.empty() ? "?" : oneMinute;
}

ImageRgba8 decodeAny(const std::vector<std::uint8_t>& bytes, FrameFormat format) {
  if (format == FrameFormat::WebpLossy || format == FrameFormat::WebpLossless) {
    auto r = glint::renderer::decodeWebp(bytes);
    if (!r) {
      std::fprintf(stderr, "decode failed: %s\n", r.error().c_str());
      std::exit(1);
    }
    return r.value();
  }
  auto r = glint::renderer::readImageFromMemory(bytes);
  if (!r) {
    std::fprintf(stderr, "decode failed: %s\n", r.error().c_str());
    std::exit(1);
  }
  return glint::renderer::toSrgb8(r.value());
}

// ---------------------------------------------------------------------------------------------
// Formatting.

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Three significant figures, as fit_bench prints times.
std::string ms(double v) {
  if (v >= 100) return fixed(v, 0);
  if (v >= 10) return fixed(v, 1);
  if (v >= 1) return fixed(v, 2);
  return fixed(v, 3);
}

std::string kb(std::size_t bytes) {
  const double k = static_cast<double>(bytes) / 1000.0;
  return k >= 100 ? fixed(k, 0) : fixed(k, 1);
}

std::string db(double v) {
  return std::isinf(v) ? "exact" : fixed(v, 1);
}

double transferMs(std::size_t bytes, double mbps) {
  return static_cast<double>(bytes) * 8.0 / (mbps * 1e3);
}

struct Choice {
  const Cell* cell = nullptr;
  const Measure* measure = nullptr;
  double latencyMs = 0;  // encode + transfer
};

// Moving: PSNR floor, encode fits the 30 fps frame beside the render, the stream fits the link;
// then the least encode + transfer time.
Choice chooseMoving(const std::vector<Cell>& cs, const std::vector<Measure>& ms_, double budgetMs,
                    double mbps) {
  Choice best;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const Measure& m = ms_[i];
    if (cs[i].lossless || m.psnr < kMinMovingPsnrDb || m.wall() > budgetMs) continue;
    if (static_cast<double>(m.bytes) * 8.0 * kFps > mbps * 1e6) continue;
    const double latency = m.wall() + transferMs(m.bytes, mbps);
    if (!best.cell || latency < best.latencyMs) best = {&cs[i], &m, latency};
  }
  return best;
}

// Resting: colour-exact; the least encode + transfer time.
Choice chooseResting(const std::vector<Cell>& cs, const std::vector<Measure>& ms_, double mbps) {
  Choice best;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const Measure& m = ms_[i];
    if (!cs[i].lossless) continue;
    const double latency = m.wall() + transferMs(m.bytes, mbps);
    if (!best.cell || latency < best.latencyMs) best = {&cs[i], &m, latency};
  }
  return best;
}

// When the link is not known: the cell whose encode + transfer time is closest to the best
// choice on both links (the least worst-case ratio), among those that qualify on both.
struct Robust {
  const Cell* cell = nullptr;
  double worstRatio = 0;
};

Robust chooseRobust(const std::vector<Cell>& cs, const std::vector<Measure>& m, double budgetMs,
                    bool resting, const std::vector<double>& links) {
  std::vector<double> best;
  for (double mbps : links) {
    const Choice c = resting ? chooseResting(cs, m, mbps) : chooseMoving(cs, m, budgetMs, mbps);
    if (!c.cell) return {};
    best.push_back(c.latencyMs);
  }
  Robust out;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    double worst = 0;
    bool qualifies = true;
    for (std::size_t l = 0; l < links.size() && qualifies; ++l) {
      const double mbps = links[l];
      const Measure& x = m[i];
      if (resting) {
        qualifies = cs[i].lossless;
      } else {
        qualifies = !cs[i].lossless && x.psnr >= kMinMovingPsnrDb && x.wall() <= budgetMs &&
                    static_cast<double>(x.bytes) * 8.0 * kFps <= mbps * 1e6;
      }
      worst = std::max(worst, (x.wall() + transferMs(x.bytes, mbps)) / best[l]);
    }
    if (qualifies && (!out.cell || worst < out.worstRatio)) out = {&cs[i], worst};
  }
  return out;
}

std::string describe(const Choice& c, double mbps) {
  if (!c.cell) return "nothing qualifies";
  return "**" + c.cell->encoder + " " + c.cell->settings + "**: " + ms(c.measure->wall()) +
         " ms to encode + " + ms(transferMs(c.measure->bytes, mbps)) + " ms to send " +
         kb(c.measure->bytes) + " KB = " + ms(c.latencyMs) + " ms, " + db(c.measure->psnr) +
         (std::isinf(c.measure->psnr) ? "" : " dB");
}

const Measure* find(const std::vector<Cell>& cs, const std::vector<Measure>& m,
                    const std::string& encoder, const std::string& settings) {
  for (std::size_t i = 0; i < cs.size(); ++i)
    if (cs[i].encoder == encoder && cs[i].settings == settings) return &m[i];
  return nullptr;
}

struct Options {
  std::string markdown;
  std::string command = "encode_bench";
  std::string framesDir;
  int reps = 15;
  bool quick = false;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--markdown") {
      o.markdown = next();
    } else if (a == "--command") {
      o.command = next();
    } else if (a == "--frames") {
      o.framesDir = next();
    } else if (a == "--reps") {
      o.reps = std::max(1, std::atoi(next().c_str()));
    } else if (a == "--quick") {
      o.quick = true;
    } else {
      std::fprintf(stderr,
                   "usage: encode_bench [--markdown FILE] [--command TEXT] [--reps N] [--quick] "
                   "[--frames DIR]\n");
      std::exit(2);
    }
  }
  if (o.quick) o.reps = 1;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
  const std::string loadStart = loadAverage();
  const auto started = std::chrono::steady_clock::now();

  std::vector<Frame> frames;
  if (opt.quick) {
    frames.push_back({"128 x 96", syntheticFrame(128, 96), kRender512Ms});
  } else {
    frames.push_back({"512 x 512", syntheticFrame(512, 512), kRender512Ms});
    frames.push_back({"1280 x 1024", syntheticFrame(1280, 1024), kRender1280Ms});
    frames.push_back({"512 x 512, textured", syntheticFrame(512, 512, true), kRender512Ms});
  }
  if (!opt.framesDir.empty())
    for (const Frame& f : frames) {
      std::string name = f.name;
      name.erase(std::remove(name.begin(), name.end(), ' '), name.end());
      std::replace(name.begin(), name.end(), ',', '-');
      const std::string path = opt.framesDir + "/encode-bench-" + name + ".png";
      auto w = glint::renderer::writeImage(path, f.image);
      if (!w) std::fprintf(stderr, "%s\n", w.error().c_str());
    }

  const std::vector<Cell> cs = cells();
  std::vector<std::vector<Measure>> results(frames.size(), std::vector<Measure>(cs.size()));

  // Warm-up: one encode per cell, which also gives the bytes and the PSNR.
  for (std::size_t f = 0; f < frames.size(); ++f)
    for (std::size_t c = 0; c < cs.size(); ++c) {
      auto bytes = glint::renderer::encodeFrame(frames[f].image, cs[c].options);
      if (!bytes) {
        std::fprintf(stderr, "%s %s: %s\n", cs[c].encoder.c_str(), cs[c].settings.c_str(),
                     bytes.error().c_str());
        return 1;
      }
      results[f][c].bytes = bytes->size();
      results[f][c].psnr =
          glint::renderer::psnr(frames[f].image, decodeAny(bytes.value(), cs[c].options.format));
    }
  // Round robin: each round encodes every cell once, so a burst of load spreads over all cells.
  for (int rep = 0; rep < opt.reps; ++rep)
    for (std::size_t f = 0; f < frames.size(); ++f)
      for (std::size_t c = 0; c < cs.size(); ++c) {
        const double cpu0 = threadCpuMs();
        const auto t0 = std::chrono::steady_clock::now();
        auto bytes = glint::renderer::encodeFrame(frames[f].image, cs[c].options);
        const auto t1 = std::chrono::steady_clock::now();
        const double cpu1 = threadCpuMs();
        if (!bytes || bytes->size() != results[f][c].bytes) {
          std::fprintf(stderr, "encode changed between runs: %s %s\n", cs[c].encoder.c_str(),
                       cs[c].settings.c_str());
          return 1;
        }
        results[f][c].wallMs.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        results[f][c].cpuMs.push_back(cpu1 - cpu0);
      }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const std::string loadEnd = loadAverage();

  // ---- the section
  std::ostringstream s;
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  std::string buildType = GLINT_BUILD_TYPE;
  if (buildType.empty()) buildType = "(no CMAKE_BUILD_TYPE)";
#ifndef NDEBUG
  buildType += ", assertions on";
#endif

  s << "## Encoding: frames for the browser\n\n";
  s << "Written by `bench/encode_bench.cpp`, run as `" << opt.command
    << "` from the repository root on " << date << ": " << glint::bench::machineSummary()
    << ", build type " << buildType << ", libwebp " << GLINT_LIBWEBP_VERSION << ", OpenImageIO "
    << GLINT_OIIO_VERSION << ". One thread: `encodeFrame` runs libwebp with `thread_level` 0 and "
    << "OpenImageIO's JPEG and PNG writers are single-threaded."
    << (opt.quick ? " **Quick run (one repetition, small frame): not for reading.**" : "")
    << "\n\n";
  s << "The frame is synthetic but built like a render: a red sphere, Lambert-shaded, with a "
       "stylised highlight (a trefoil drawn in the tangent plane around the half vector, a "
       "one-pixel edge, as Pacanowski et al. 2008 shape them) and a faint glossy lobe, over a "
       "dark blue-grey vignette; 4 samples per pixel, sRGB-encoded 8-bit RGBA, opaque. It is "
       "smoother than a textured render, so the *textured* frame (the same at 512 x 512 with a "
       "24 x 12 checker painted into the albedo, +-15%) checks that the conclusions survive "
       "texture edges. Each time is the median of "
    << opt.reps
    << " encodes after one warm-up, taken round-robin over all cells and frames (each round "
       "encodes every cell once), wall time and the thread's CPU time. PSNR is over RGB against "
       "the raw frame after decoding (libwebp, or OpenImageIO for JPEG and PNG). 1-minute load "
       "average "
    << loadStart << " at the start and " << loadEnd << " at the end; the run took "
    << fixed(seconds, 1) << " s.\n\n";

  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Frame& fr = frames[f];
    const double raw = static_cast<double>(fr.image.pixels.size());
    s << "### " << fr.name << "\n\n";
    s << "| encoder | settings | median ms | CPU ms | KB | bits/pixel | PSNR dB | Mbit/s at 30 "
         "fps |\n";
    s << "|---|---|---:|---:|---:|---:|---:|---:|\n";
    for (std::size_t c = 0; c < cs.size(); ++c) {
      const Measure& m = results[f][c];
      s << "| " << cs[c].encoder << " | " << cs[c].settings << " | " << ms(m.wall()) << " | "
        << ms(m.cpu()) << " | " << kb(m.bytes) << " | "
        << fixed(static_cast<double>(m.bytes) * 8.0 / (raw / 4), 2) << " | " << db(m.psnr) << " | "
        << fixed(static_cast<double>(m.bytes) * 8.0 * kFps / 1e6, 1) << " |\n";
    }
    s << "\n";
  }

  // ---- conclusions
  s << "### What to send\n\n";
  s << "Rules, fixed before the numbers: while the picture moves, a lossy frame with PSNR >= "
    << fixed(kMinMovingPsnrDb, 0) << " dB whose encode fits a " << fixed(kFps, 0)
    << " fps frame beside the render (33.3 ms minus llvmpipe's render time of a 35k-triangle "
       "sphere, docs/architecture.md, \"Measurements the code relies on\": "
    << fixed(kRender512Ms, 1) << " ms at 512 x 512 and " << fixed(kRender1280Ms, 1)
    << " ms at 1280 x 1024) and whose stream fits the link; of those, the least encode + "
       "transfer time. At rest, one colour-exact (lossless) frame, again the least encode + "
       "transfer time. Two links: "
    << fixed(kRemoteMbps, 0) << " Mbit/s (a remote browser) and " << fixed(kLocalMbps, 0)
    << " Mbit/s (LAN or the same machine). Browser decode is not in these numbers (the same "
       "section: WebP to canvas 12.5 ms at 512 x 512, 30 ms at 1280 x 1024), nor how JPEG's 4:2:0 "
       "chroma and ringing look on a highlight's sharp edge: PSNR weighs every pixel alike, and "
       "the highlight is a small part of the frame.\n\n";
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const double budget = 1000.0 / kFps - frames[f].renderMs;
    s << "- " << frames[f].name << " (encode budget " << ms(budget) << " ms):\n";
    for (double mbps : {kRemoteMbps, kLocalMbps}) {
      s << "  - at " << fixed(mbps, 0)
        << " Mbit/s, moving: " << describe(chooseMoving(cs, results[f], budget, mbps), mbps)
        << "; at rest: " << describe(chooseResting(cs, results[f], mbps), mbps) << ".\n";
    }
  }
  s << "\n";

  // In short: the choice for an unknown link, per frame.
  s << "In short, for a link of unknown speed (the choice whose encode + transfer time is within "
       "the smallest factor of the best on both links):\n\n";
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const double budget = 1000.0 / kFps - frames[f].renderMs;
    const Robust moving = chooseRobust(cs, results[f], budget, false, {kRemoteMbps, kLocalMbps});
    const Robust resting = chooseRobust(cs, results[f], budget, true, {kRemoteMbps, kLocalMbps});
    s << "- " << frames[f].name << ": stream **"
      << (moving.cell ? moving.cell->encoder + " " + moving.cell->settings : "nothing qualifies")
      << "** while the picture moves";
    if (moving.cell) s << " (within " << fixed(moving.worstRatio, 2) << "x of the best)";
    s << "; send **"
      << (resting.cell ? resting.cell->encoder + " " + resting.cell->settings : "nothing qualifies")
      << "** once it rests";
    if (resting.cell) s << " (within " << fixed(resting.worstRatio, 2) << "x)";
    s << ".\n";
  }
  s << "\n";

  // Per frame: the link speed below which the smaller of two encodings gets to the browser
  // first (encode + transfer), from the medians.
  s << "Break-even links (below the speed given, the second of the pair reaches the browser "
       "first, counting encode + transfer):\n\n";
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::vector<Measure>& m = results[f];
    s << "- " << frames[f].name << ":";
    const char* sep = " ";
    auto pair = [&](const char* e1, const char* s1, const char* e2, const char* s2) {
      const Measure* a = find(cs, m, e1, s1);
      const Measure* b = find(cs, m, e2, s2);
      if (!a || !b) return;
      s << sep << e1 << " " << s1 << " vs " << e2 << " " << s2 << ": ";
      sep = "; ";
      const double savedBits = (static_cast<double>(a->bytes) - static_cast<double>(b->bytes)) * 8;
      const double extraMs = b->wall() - a->wall();
      if (savedBits <= 0 && extraMs >= 0) {
        s << "never (the second is no smaller and no faster)";
      } else if (savedBits >= 0 && extraMs <= 0) {
        s << "always (the second is smaller and faster)";
      } else {
        s << fixed(savedBits / (extraMs * 1e3), 1) << " Mbit/s";
      }
    };
    pair("JPEG (OpenImageIO)", "q75", "WebP lossy", "q75, method 0");
    pair("WebP lossy", "q75, method 0", "WebP lossy", "q75, method 4");
    pair("WebP lossless", "level 0", "WebP lossless", "level 6");
    pair("PNG (OpenImageIO)", "zlib level 1", "WebP lossless", "level 0");
    s << ".\n";
  }
  s << "\n";

  std::string body = s.str();
  while (!body.empty() && body.back() == '\n') body.pop_back();
  std::puts(body.c_str());
  if (!opt.markdown.empty()) {
    const std::filesystem::path parent = std::filesystem::path(opt.markdown).parent_path();
    std::error_code ec;
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    if (!glint::bench::writeSection(opt.markdown, "encode-bench", body)) {
      std::fprintf(stderr, "cannot write %s\n", opt.markdown.c_str());
      return 1;
    }
    std::fprintf(stderr, "wrote the encode-bench section of %s\n", opt.markdown.c_str());
  }
  return 0;
}
