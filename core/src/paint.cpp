#include "paint.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <type_traits>
#include <utility>

#include <glm/geometric.hpp>

#include "glint/core/evaluator.h"
#include "glint/core/gradient.h"
#include "glint/core/layer_description.h"

namespace glint::paint {

namespace {

int tileCount(int size) {
  return (size + kTileSize - 1) / kTileSize;
}

// Texel range of tile (tx, ty) in a layer of `size`.
struct TileRect {
  int x0, y0, x1, y1;  // half-open
};
TileRect tileRect(int size, int tx, int ty) {
  return {tx * kTileSize, ty * kTileSize, std::min(size, (tx + 1) * kTileSize),
          std::min(size, (ty + 1) * kTileSize)};
}

// Texel (x, y) of a row-major layer `width` wide. The loops below write through the span of
// texels() (one copy-on-write check per op), not through the non-const at() (one per texel).
std::size_t texelIndex(int width, int x, int y) {
  return static_cast<std::size_t>(y) * width + x;
}

double distanceToSegment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return glm::distance(p, a + t * ab);
}

// The plane point where a texel of a configuration's layer lands, through its own curve.
Vec2 planeFromLayer(const Highlight& h, const Configuration& c, Vec2 layerPoint) {
  const Vec2 uv = layerFromTexture(c.parameterisation, layerPoint);  // the swap is its own inverse
  const Vec2 sTheta = normalisedPolarFromTexture(c.parameterisation, uv);
  const double d = evaluateCurve(h.angles, c.points, sTheta.y).radius;
  const double r = sTheta.x * d;
  return {r * std::cos(sTheta.y), r * std::sin(sTheta.y)};
}

template <typename Texel>
void blurLayer(Layer<Texel>& layer, double sigma, bool wrapHorizontal) {
  if (sigma <= 0) return;
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<double> kernel(2 * radius + 1);
  double sum = 0;
  for (int i = -radius; i <= radius; ++i)
    sum += kernel[i + radius] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& k : kernel) k /= sum;
  const int w = layer.width(), hgt = layer.height();
  Layer<Texel> tmp(w, hgt, Texel(0));  // the first pass writes every texel
  {
    const std::span<const Texel> src = std::as_const(layer).texels();
    const std::span<Texel> dst = tmp.texels();
    for (int y = 0; y < hgt; ++y)
      for (int x = 0; x < w; ++x) {
        double acc = 0;
        for (int i = -radius; i <= radius; ++i) {
          int xi = x + i;
          xi = wrapHorizontal ? ((xi % w) + w) % w : std::clamp(xi, 0, w - 1);
          acc += kernel[i + radius] * src[texelIndex(w, xi, y)];
        }
        dst[texelIndex(w, x, y)] = static_cast<Texel>(acc);
      }
  }
  const std::span<const Texel> src = std::as_const(tmp).texels();
  const std::span<Texel> dst = layer.texels();
  for (int y = 0; y < hgt; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      for (int i = -radius; i <= radius; ++i)
        acc += kernel[i + radius] * src[texelIndex(w, x, std::clamp(y + i, 0, hgt - 1))];
      dst[texelIndex(w, x, y)] = static_cast<Texel>(acc);
    }
}

// Writes saved tiles (validated for the layer) back into a layer's texels.
template <typename Texel>
void restoreInto(Layer<Texel>& layer, int channelCount, const std::vector<LayerTile>& tiles) {
  const int size = layer.width();
  const std::span<Texel> texels = layer.texels();
  for (const LayerTile& t : tiles) {
    const TileRect r = tileRect(size, t.x, t.y);
    std::size_t i = 0;
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        Texel& texel = texels[texelIndex(size, x, y)];
        if constexpr (std::is_same_v<Texel, float>) {
          texel = t.texels[i];
        } else {
          for (int k = 0; k < 3; ++k) texel[k] = t.texels[i + k];
        }
        i += channelCount;
      }
  }
}

}  // namespace

int channels(LayerKind kind) {
  return kind == LayerKind::Color ? 3 : 1;
}

std::vector<LayerTile> saveTiles(const Configuration& c, LayerKind kind,
                                 const std::vector<std::pair<int, int>>& tiles) {
  const int size = c.intensity.width();
  const int ch = channels(kind);
  std::vector<LayerTile> out;
  out.reserve(tiles.size());
  for (auto [tx, ty] : tiles) {
    const TileRect r = tileRect(size, tx, ty);
    LayerTile t{tx, ty, {}};
    t.texels.reserve(static_cast<std::size_t>(r.x1 - r.x0) * (r.y1 - r.y0) * ch);
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        if (kind == LayerKind::Color) {
          const glm::vec3& v = c.color.at(x, y);
          t.texels.insert(t.texels.end(), {v.x, v.y, v.z});
        } else {
          t.texels.push_back(c.intensity.at(x, y));
        }
      }
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<LayerTile> saveAllTiles(const Configuration& c, LayerKind kind) {
  const int n = tileCount(c.intensity.width());
  std::vector<std::pair<int, int>> all;
  for (int ty = 0; ty < n; ++ty)
    for (int tx = 0; tx < n; ++tx) all.emplace_back(tx, ty);
  return saveTiles(c, kind, all);
}

void restoreTiles(Configuration& c, LayerKind kind, const std::vector<LayerTile>& tiles) {
  if (tiles.empty()) return;  // writes nothing: the layer may stay shared with its copies
  if (kind == LayerKind::Color) {
    restoreInto(c.color, channels(kind), tiles);
  } else {
    restoreInto(c.intensity, channels(kind), tiles);
  }
}

std::vector<Problem> validateTiles(int layerSize, LayerKind kind,
                                   const std::vector<LayerTile>& tiles) {
  std::vector<Problem> problems;
  const int n = tileCount(layerSize);
  const int ch = channels(kind);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const LayerTile& t = tiles[i];
    const std::string at = "/" + std::to_string(i);
    if (t.x < 0 || t.x >= n || t.y < 0 || t.y >= n) {
      problems.push_back({at, "tile lies outside the " + std::to_string(n) + " x " +
                                  std::to_string(n) + " tile grid"});
      continue;
    }
    const TileRect r = tileRect(layerSize, t.x, t.y);
    const std::size_t expected = static_cast<std::size_t>(r.x1 - r.x0) * (r.y1 - r.y0) * ch;
    if (t.texels.size() != expected) {
      problems.push_back({at + "/data", "must hold " + std::to_string(expected) + " values"});
      continue;
    }
    for (float v : t.texels)
      if (!std::isfinite(v) || v < 0 || v > 1e4) {
        problems.push_back({at + "/data", "values must be finite, >= 0 and <= 10000"});
        break;
      }
  }
  return problems;
}

std::vector<Vec2> toLayerSpace(const Highlight& h, const Configuration& c, PaintSpace space,
                               const std::vector<Vec2>& points) {
  if (space == PaintSpace::Layer) return points;
  std::vector<Vec2> out;
  out.reserve(points.size());
  for (const Vec2& p : points) {
    const double r = glm::length(p);
    const double theta = r > 0 ? wrapAngle(std::atan2(p.y, p.x)) : 0.0;
    const double d = evaluateCurve(h.angles, c.points, theta).radius;
    out.push_back(
        layerFromTexture(c.parameterisation, textureCoordinates(c.parameterisation, r / d, theta)));
  }
  return out;
}

namespace {

/// The first and last texel of a layer of `size` texels whose centre a span of layer space from
/// `lo` to `hi` may cover (first > last: none). Clamped in double before the conversion: a stroke
/// may reach far outside the layer (any finite point is valid), and converting a value beyond
/// int's range is undefined (x86 gives INT_MIN, and a stroke from inside the layer to a far point
/// painted nothing).
int firstTexel(double lo, int size) {
  const double t = std::floor(lo * size - 0.5);
  if (!(t > 0)) return 0;  // also NaN
  return t >= size ? size : static_cast<int>(t);
}
int lastTexel(double hi, int size) {
  const double t = std::ceil(hi * size - 0.5);
  if (!(t < size - 1)) return t >= size - 1 ? size - 1 : -1;  // NaN: none
  return t <= -1 ? -1 : static_cast<int>(t);
}

}  // namespace

Coverage brushCoverage(const Highlight& h, const Configuration& c, const BrushStrokeOp& op) {
  Coverage cov;
  cov.size = h.layerSize;
  const int size = h.layerSize;
  cov.values.assign(static_cast<std::size_t>(size) * size, 0.f);
  const std::vector<Vec2> pts = toLayerSpace(h, c, op.space, op.points);
  const bool wrap = c.parameterisation == Parameterisation::Polar;
  // Horizontal copies to visit so a stroke near the seam of a polar layer paints both sides.
  const std::vector<double> shifts =
      wrap ? std::vector<double>{-1.0, 0.0, 1.0} : std::vector<double>{0.0};
  const std::size_t segments = pts.size() == 1 ? 1 : pts.size() - 1;
  for (std::size_t i = 0; i < segments; ++i) {
    const Vec2 a0 = pts[i];
    const Vec2 b0 = pts[std::min(i + 1, pts.size() - 1)];
    for (double shift : shifts) {
      const Vec2 a = a0 + Vec2(shift, 0), b = b0 + Vec2(shift, 0);
      const double lo_x = std::min(a.x, b.x) - op.radius, hi_x = std::max(a.x, b.x) + op.radius;
      const double lo_y = std::min(a.y, b.y) - op.radius, hi_y = std::max(a.y, b.y) + op.radius;
      const int x0 = firstTexel(lo_x, size), x1 = lastTexel(hi_x, size);
      const int y0 = firstTexel(lo_y, size), y1 = lastTexel(hi_y, size);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const Vec2 p((x + 0.5) / size, (y + 0.5) / size);
          const double q = distanceToSegment(p, a, b) / op.radius;
          if (q >= 1) continue;
          const double f = q <= op.hardness ? 1.0 : 1.0 - smoothstep(op.hardness, 1.0, q);
          float& v = cov.values[static_cast<std::size_t>(y) * size + x];
          v = std::max(v, static_cast<float>(f));
        }
    }
  }
  const int n = tileCount(size);
  for (int ty = 0; ty < n; ++ty)
    for (int tx = 0; tx < n; ++tx) {
      const TileRect r = tileRect(size, tx, ty);
      bool touched = false;
      for (int y = r.y0; y < r.y1 && !touched; ++y)
        for (int x = r.x0; x < r.x1 && !touched; ++x)
          touched = cov.values[static_cast<std::size_t>(y) * size + x] > 0;
      if (touched) cov.tiles.emplace_back(tx, ty);
    }
  return cov;
}

void applyBrush(Configuration& c, const BrushStrokeOp& op, const Coverage& coverage) {
  // Coverage is 0 outside its tiles. None: nothing to write, and the layer stays shared.
  if (coverage.tiles.empty()) return;
  const int size = coverage.size;
  const Rgb target = op.eraser ? Rgb(0) : op.color;
  const double targetValue = op.eraser ? 0.0 : op.value;
  const std::span<glm::vec3> colors =
      op.layer == LayerKind::Color ? c.color.texels() : std::span<glm::vec3>();
  const std::span<float> intensities =
      op.layer == LayerKind::Intensity ? c.intensity.texels() : std::span<float>();
  for (auto [tx, ty] : coverage.tiles) {
    const TileRect r = tileRect(size, tx, ty);
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        const std::size_t i = texelIndex(size, x, y);
        const double a = op.opacity * coverage.values[i];
        if (a <= 0) continue;
        if (op.layer == LayerKind::Color) {
          glm::vec3& t = colors[i];
          t = glm::vec3(Rgb(t) + (target - Rgb(t)) * a);
        } else {
          float& t = intensities[i];
          t = static_cast<float>(t + (targetValue - t) * a);
        }
      }
  }
}

void applyGradient(const Highlight& h, Configuration& c, const GradientOp& op) {
  const int size = h.layerSize;
  const std::span<glm::vec3> colors =
      op.layer == LayerKind::Color ? c.color.texels() : std::span<glm::vec3>();
  const std::span<float> intensities =
      op.layer == LayerKind::Intensity ? c.intensity.texels() : std::span<float>();
  // The per-texel code is layer_description.h's rasteriser's (gradient.h's t and stop colour,
  // blendGradient), so a layer-space gradient gives the texels of its description exactly.
  // Plane-space gradients read the curve, which the loop does not change.
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      Vec2 p((x + 0.5) / size, (y + 0.5) / size);
      if (op.space == PaintSpace::Plane) p = planeFromLayer(h, c, p);
      const Rgb g = gradientColor(op.stops, gradientParameter(op.kind, op.start, op.end, p));
      if (op.layer == LayerKind::Color) {
        glm::vec3& texel = colors[texelIndex(size, x, y)];
        texel = blendGradient(texel, g, op.opacity);
      } else {
        float& texel = intensities[texelIndex(size, x, y)];
        texel = blendGradient(texel, g, op.opacity);
      }
    }
}

void applyFilter(Configuration& c, const FilterOp& op) {
  switch (op.kind) {
    case FilterKind::Gain:
      for (float& v : c.intensity.texels()) v = static_cast<float>(std::min(v * op.amount, 1e4));
      break;
    case FilterKind::Gamma:
      for (float& v : c.intensity.texels())
        v = static_cast<float>(std::pow(static_cast<double>(v), op.amount));
      break;
    case FilterKind::Blur:
      blurLayer(c.intensity, op.amount, c.parameterisation == Parameterisation::Polar);
      break;
  }
}

void applySetLayer(Configuration& c, int layerSize, const SetLayerOp& op) {
  if (op.layer == LayerKind::Color) {
    ColorLayer src(op.width, op.height, glm::vec3(0));
    const std::span<glm::vec3> texels = src.texels();
    for (std::size_t i = 0; i < texels.size(); ++i)
      texels[i] = {op.pixels[3 * i], op.pixels[3 * i + 1], op.pixels[3 * i + 2]};
    c.color = resampled(src, layerSize, layerSize);
  } else {
    IntensityLayer src(op.width, op.height, 0.f);
    std::copy(op.pixels.begin(), op.pixels.end(), src.texels().begin());
    c.intensity = resampled(src, layerSize, layerSize);
  }
}

}  // namespace glint::paint
