#include "glint/renderer/gpu_data.h"

#include <algorithm>
#include <cmath>

#include "glint/core/blend.h"
#include "glint/core/evaluator.h"

namespace glint::renderer {

bool layersShared(const Highlight& a, const Highlight& b) {
  if (a.layerSize != b.layerSize || a.configs.size() != b.configs.size()) return false;
  for (std::size_t k = 0; k < a.configs.size(); ++k) {
    const Configuration& x = a.configs[k];
    const Configuration& y = b.configs[k];
    if (x.parameterisation != y.parameterisation || !x.color.sharesStorageWith(y.color) ||
        !x.intensity.sharesStorageWith(y.intensity) || !x.color.sharesDescriptionWith(y.color) ||
        !x.intensity.sharesDescriptionWith(y.intensity))
      return false;
  }
  return true;
}

GpuHighlight packHighlight(const Highlight& h, int lutSize, const StorageOptions& storage,
                           const GpuHighlight* sameLayers) {
  GpuHighlight g;
  g.pointCount = static_cast<int>(h.angles.size());
  g.configCount = static_cast<int>(h.configs.size());
  g.layerSize = h.layerSize;
  g.curveValues.reserve(static_cast<std::size_t>(g.pointCount) * (g.configCount + 1) * 4);
  for (const Configuration& c : h.configs)
    for (int i = 0; i < g.pointCount; ++i) {
      const int next = (i + 1) % g.pointCount;
      const double len =
          next > i ? h.angles[next] - h.angles[i] : h.angles[0] + kTwoPi - h.angles[i];
      const double p0 = c.points[i].radius, p1 = c.points[next].radius;
      const double m0 = len * c.points[i].tangentRight, m1 = len * c.points[next].tangentLeft;
      g.curveValues.insert(g.curveValues.end(), {static_cast<float>(p0), static_cast<float>(m0),
                                                 static_cast<float>(3 * (p1 - p0) - 2 * m0 - m1),
                                                 static_cast<float>(2 * (p0 - p1) + m0 + m1)});
    }
  for (double a : h.angles)
    g.curveValues.insert(g.curveValues.end(), {static_cast<float>(a), 0.f, 0.f, 0.f});

  g.maxCurveRadius = static_cast<float>(kMinCurveRadius);
  for (const Configuration& c : h.configs)
    for (int i = 0; i < g.pointCount; ++i) {
      const int next = (i + 1) % g.pointCount;
      const double h0 =
          next > i ? h.angles[next] - h.angles[i] : h.angles[0] + kTwoPi - h.angles[i];
      const ControlPoint& p0 = c.points[i];
      const ControlPoint& p1 = c.points[next];
      const double bound = std::max({p0.radius, p0.radius + h0 * p0.tangentRight / 3,
                                     p1.radius - h0 * p1.tangentLeft / 3, p1.radius});
      // Rounded up to the next float so the float comparison in the shader stays conservative.
      g.maxCurveRadius =
          std::max(g.maxCurveRadius, std::nextafter(static_cast<float>(bound), 1e30f));
    }
  if (lutSize > 0) {
    // The same samples as the CPU twin (HighlightEvaluator with a LUT), rounded to float.
    const HighlightEvaluator twin(h, EvaluatorOptions{lutSize});
    g.lutSize = lutSize;
    const std::vector<double>& lut = twin.curveLut();
    for (int k = 0; k < g.configCount; ++k)
      for (int j = 0; j < lutSize; ++j) {
        const double d0 = lut[static_cast<std::size_t>(k) * lutSize + j];
        const double d1 = lut[static_cast<std::size_t>(k) * lutSize + (j + 1) % lutSize];
        g.lutValues.insert(g.lutValues.end(),
                           {static_cast<float>(d0), static_cast<float>(d1 - d0)});
      }
  }

  const std::size_t slice = static_cast<std::size_t>(h.layerSize) * h.layerSize;
  g.layerTexels.reserve(slice * 4 * h.configs.size());
  for (const Configuration& c : h.configs) {
    const auto color = c.color.texels();
    const auto intensity = c.intensity.texels();
    for (std::size_t i = 0; i < slice; ++i)
      g.layerTexels.insert(g.layerTexels.end(), {color[i].x, color[i].y, color[i].z, intensity[i]});
    // A described layer's constant is its fill, the start of its gradients' blend.
    const glm::vec3 colorConstant = c.color.description() ? c.color.description()->fill
                                    : color.empty()       ? glm::vec3(0)
                                                          : color[0];
    const float intensityConstant = c.intensity.description() ? c.intensity.description()->fill
                                    : intensity.empty()       ? 0.f
                                                              : intensity[0];
    g.constantLayers.push_back({colorConstant, intensityConstant});
  }

  if (sameLayers) {
    g.layerStorage = sameLayers->layerStorage;
    g.storedLayers = sameLayers->storedLayers;
  } else {
    g.layerStorage = chooseLayerStorage(h, storage);
    g.storedLayers = encodeLayers(h, g.layerStorage);
  }
  g.layerParameters = encodeLayerParameters(h, g.layerStorage);
  const std::vector<LayerParameterIndex> index = layerParameterIndex(h, g.layerStorage);
  for (int k = 0; k < g.configCount; ++k) {
    const LayerStorage& st = g.layerStorage;
    auto source = [&](LayerKind layer, int offset) {
      switch (st.source(k, layer)) {
        case LayerSource::Description:
          return offset;
        case LayerSource::Texture:
          return -1;
        case LayerSource::Constant:
          break;
      }
      return -2;
    };
    const LayerParameterIndex& i = index[static_cast<std::size_t>(k)];
    g.layerSources.push_back({st.sliceOf(k), source(LayerKind::Color, i.colorOffset),
                              source(LayerKind::Intensity, i.intensityOffset),
                              i.colorCount + 8 * i.intensityCount});
  }

  std::vector<Vec3> keys;
  for (const Configuration& c : h.configs) keys.push_back(c.key);
  const KeyBlender blender(keys);
  if (blender.mode() == BlendMode::Canonical)
    for (int k = 0; k < 3; ++k) g.canonicalAxis[k] = blender.canonicalAxis(k);
  for (Vec2 p : blender.projectedKeys()) g.keyProjected.push_back(glm::vec2(p));
  g.triangles = blender.triangles();
  g.hullEdges = blender.hullEdges();
  for (std::size_t k = 0; k < keys.size(); ++k) {
    g.keyGroup.push_back(blender.groupOf(static_cast<int>(k)));
    g.keyShare.push_back(static_cast<float>(blender.shareOf(static_cast<int>(k))));
  }
  return g;
}

std::size_t layerSliceFloats(const GpuHighlight& g) {
  return static_cast<std::size_t>(g.layerSize) * g.layerSize * 4;
}

}  // namespace glint::renderer
