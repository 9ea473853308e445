#include "glint/core/evaluator.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "glint/core/layer_description.h"

namespace glint {

namespace {

std::vector<Vec3> keysOf(const Highlight& h) {
  std::vector<Vec3> keys;
  keys.reserve(h.configs.size());
  for (const Configuration& c : h.configs) keys.push_back(c.key);
  return keys;
}

}  // namespace

Vec2 textureCoordinates(Parameterisation p, double s, double theta) {
  if (p == Parameterisation::Polar) return {s, theta / kTwoPi};
  return {0.5 + 0.5 * s * std::cos(theta), 0.5 + 0.5 * s * std::sin(theta)};
}

Vec2 normalisedPolarFromTexture(Parameterisation p, Vec2 uv) {
  if (p == Parameterisation::Polar) return {uv.x, wrapAngle(uv.y * kTwoPi)};
  const Vec2 c = 2.0 * uv - 1.0;
  const double s = glm::length(c);
  return {s, s > 0 ? wrapAngle(std::atan2(c.y, c.x)) : 0.0};
}

Vec2 layerFromTexture(Parameterisation p, Vec2 uv) {
  // Polar: angle along the rows, radius across them (paper section 4).
  return p == Parameterisation::Polar ? Vec2(uv.y, uv.x) : uv;
}

HorizontalWrap layerWrap(Parameterisation p) {
  return p == Parameterisation::Polar ? HorizontalWrap::Repeat : HorizontalWrap::Clamp;
}

HighlightEvaluator::HighlightEvaluator(const Highlight& highlight, EvaluatorOptions options)
    : highlight_(&highlight),
      blender_(keysOf(highlight)),
      uniformAngles_(anglesAreUniform(highlight.angles)) {
  const std::size_t side = static_cast<std::size_t>(std::max(highlight.layerSize, 0));
  consistent_ = !highlight.angles.empty() && !highlight.configs.empty() &&
                highlight.configs.size() <= static_cast<std::size_t>(kMaxConfigurations);
  for (const Configuration& c : highlight.configs) {
    consistent_ = consistent_ && c.points.size() == highlight.angles.size() &&
                  c.color.size() == side * side && c.intensity.size() == side * side &&
                  c.color.width() == highlight.layerSize &&
                  c.intensity.width() == highlight.layerSize;
    LayerPlan p;
    p.colorUniform = !c.color.empty() && c.color.isUniform();
    p.intensityUniform = !c.intensity.empty() && c.intensity.isUniform();
    if (p.colorUniform) p.color = Rgb(c.color.texels()[0]);
    if (p.intensityUniform) p.intensity = c.intensity.texels()[0];
    plans_.push_back(p);
  }
  if (consistent_ && options.curveLutSize > 0) {
    lutSize_ = options.curveLutSize;
    const bool uniform = anglesAreUniform(highlight.angles);
    const int n = static_cast<int>(highlight.angles.size());
    for (const Configuration& c : highlight.configs)
      for (int j = 0; j < lutSize_; ++j) {
        const CurveSegment seg = locateSegment(highlight.angles, kTwoPi * j / lutSize_, uniform);
        const ControlPoint& p0 = c.points[seg.index];
        const ControlPoint& p1 = c.points[(seg.index + 1) % n];
        lut_.push_back(hermiteSegment(p0.radius, p0.tangentRight, p1.radius, p1.tangentLeft, seg.t,
                                      seg.length));
      }
  }
}

HighlightEvaluator::HighlightEvaluator(const Highlight& highlight, EvaluatorOptions options,
                                       const LayerStorage& storage)
    : HighlightEvaluator(highlight, options) {
  if (!consistent_) return;
  twin_ = true;
  storage_ = storage;
  if (storage.channels == LayerChannels::None) return;
  const std::vector<std::uint8_t> bytes = encodeLayers(highlight, storage);
  for (std::size_t k = 0; k < highlight.configs.size(); ++k) {
    const int slice = storage.sliceOf(static_cast<int>(k));
    stored_.push_back(slice < 0 ? DecodedSlice{}
                                : decodeSlice(bytes.data() + static_cast<std::size_t>(slice) *
                                                                 storage.sliceBytes(),
                                              storage));
  }
  storedWidth_ = storage.width;
  storedHeight_ = storage.height;
}

void HighlightEvaluator::shadeOnPlane(HighlightSample& out, bool withPickInfo) const {
  const Highlight& h = *highlight_;
  const int n = static_cast<int>(h.angles.size());
  const int configs = out.weights.count;
  if (!consistent_ || n == 0 || configs == 0) return;

  double d;
  if (lutSize_ > 0) {
    // Linear interpolation between the LUT's samples, blended per configuration.
    const double x = out.plane.theta / kTwoPi * lutSize_;
    const int j0 = std::min(static_cast<int>(x), lutSize_ - 1);
    const double f = x - j0;
    const int j1 = j0 + 1 == lutSize_ ? 0 : j0 + 1;
    double blended = 0;
    for (int k = 0; k < configs; ++k) {
      const double w = out.weights[k];
      if (w == 0) continue;
      const double* row = lut_.data() + static_cast<std::size_t>(k) * lutSize_;
      blended += w * (row[j0] + (row[j1] - row[j0]) * f);
    }
    d = std::max(blended, kMinCurveRadius);
  } else {
    // Blend the two control points of this segment per configuration (the curve is linear in
    // them).
    const CurveSegment seg = locateSegment(h.angles, out.plane.theta, uniformAngles_);
    const int i1 = (seg.index + 1) % n;
    double rho0 = 0, tr0 = 0, rho1 = 0, tl1 = 0;
    for (int k = 0; k < configs; ++k) {
      const double w = out.weights[k];
      if (w == 0) continue;
      const ControlPoint& p0 = h.configs[k].points[seg.index];
      const ControlPoint& p1 = h.configs[k].points[i1];
      rho0 += w * p0.radius;
      tr0 += w * p0.tangentRight;
      rho1 += w * p1.radius;
      tl1 += w * p1.tangentLeft;
    }
    d = std::max(hermiteSegment(rho0, tr0, rho1, tl1, seg.t, seg.length), kMinCurveRadius);
  }
  out.curveRadius = d;
  out.s = out.plane.radius / d;
  if (!(out.s < 1.0) || out.fade <= 0) return;

  // Every layer read has the same size (the document's, or the stored slices'), so the bilinear
  // taps depend only on the parameterisation: computed at most once for each of the two.
  BilinearTaps taps[2];
  bool haveTaps[2] = {false, false};
  const bool stored = !stored_.empty();
  const int width = stored ? storedWidth_ : h.layerSize;
  const int height = stored ? storedHeight_ : h.layerSize;
  Rgb color(0);
  double intensity = 0;
  for (int k = 0; k < configs; ++k) {
    const double w = out.weights[k];
    const Configuration& c = h.configs[k];
    const int p = static_cast<int>(c.parameterisation);
    if (withPickInfo) out.uv[k] = textureCoordinates(c.parameterisation, out.s, out.plane.theta);
    if (w == 0) continue;
    const LayerPlan& plan = plans_[k];
    if ((stored || !plan.colorUniform || !plan.intensityUniform) && !haveTaps[p]) {
      const Vec2 ab = layerFromTexture(
          c.parameterisation, textureCoordinates(c.parameterisation, out.s, out.plane.theta));
      taps[p] = bilinearTaps(width, height, ab.x, ab.y, layerWrap(c.parameterisation));
      haveTaps[p] = true;
    }
    if (twin_ && storage_.anyDescribed()) {
      // The GPU's sources (layer_storage.h): a description evaluated where the lookup lands, the
      // slice's texels, or the constant.
      const int config = static_cast<int>(k);
      const Vec2 ab = layerFromTexture(
          c.parameterisation, textureCoordinates(c.parameterisation, out.s, out.plane.theta));
      switch (storage_.source(config, LayerKind::Color)) {
        case LayerSource::Description:
          color += w * evaluateDescription(*c.color.description(), ab);
          break;
        case LayerSource::Texture:
          color += w * sampleTaps(stored_[k].color, taps[p]);
          break;
        case LayerSource::Constant:
          color += w * plan.color;
          break;
      }
      switch (storage_.source(config, LayerKind::Intensity)) {
        case LayerSource::Description:
          intensity += w * evaluateDescription(*c.intensity.description(), ab);
          break;
        case LayerSource::Texture:
          intensity += w * sampleTaps(stored_[k].intensity, taps[p]);
          break;
        case LayerSource::Constant:
          intensity += w * plan.intensity;
          break;
      }
      continue;
    }
    // A stored channel is read for every configuration, uniform or not, as the shader does.
    const ColorLayer* colorLayer =
        stored && !stored_[k].color.empty() ? &stored_[k].color : nullptr;
    const IntensityLayer* intensityLayer =
        stored && !stored_[k].intensity.empty() ? &stored_[k].intensity : nullptr;
    if (colorLayer)
      color += w * sampleTaps(*colorLayer, taps[p]);
    else
      color += w * (plan.colorUniform ? plan.color : sampleTaps(c.color, taps[p]));
    if (intensityLayer)
      intensity += w * sampleTaps(*intensityLayer, taps[p]);
    else
      intensity += w * (plan.intensityUniform ? plan.intensity : sampleTaps(c.intensity, taps[p]));
  }
  out.inside = true;
  out.color = color;
  out.intensity = intensity;
  out.highlight = color * (intensity * out.fade);
}

HighlightSample HighlightEvaluator::sample(const ShadingInputs& in) const {
  HighlightSample out;
  out.frame = makeLocalFrame(in.normal, in.tangent);
  const Vec3 light = safeNormalize(in.light, out.frame.normal);
  const Vec3 view = safeNormalize(in.view, out.frame.normal);
  out.weights = blender_.weights(localFromWorld(out.frame, light));
  out.dominant = out.weights.dominant();
  const double nDotL = glm::dot(out.frame.normal, light);
  out.planeFrame = makeSketchPlaneFrame(out.frame, mirrorDirection(out.frame.normal, light));
  out.plane = planeCoordinates(out.planeFrame, view);
  // Fade to 0 as the light reaches the horizon and as V turns away from R (evaluator.h).
  out.fade =
      smoothstep(0.0, kHorizonFadeWidth, nDotL) * smoothstep(0.0, kHorizonFadeWidth, out.plane.z);
  shadeOnPlane(out, true);
  return out;
}

Rgb HighlightEvaluator::highlight(const ShadingInputs& in) const {
  // Same steps as sample() without the pick info; kept in one place through shadeOnPlane.
  HighlightSample out;
  const LocalFrame frame = makeLocalFrame(in.normal, in.tangent);
  const Vec3 light = safeNormalize(in.light, frame.normal);
  const double nDotL = glm::dot(frame.normal, light);
  if (nDotL <= 0) return Rgb(0);
  const Vec3 view = safeNormalize(in.view, frame.normal);
  const SketchPlaneFrame plane = makeSketchPlaneFrame(frame, mirrorDirection(frame.normal, light));
  out.plane = planeCoordinates(plane, view);
  if (out.plane.z <= 0) return Rgb(0);
  out.fade =
      smoothstep(0.0, kHorizonFadeWidth, nDotL) * smoothstep(0.0, kHorizonFadeWidth, out.plane.z);
  out.weights = blender_.weights(localFromWorld(frame, light));
  shadeOnPlane(out, false);
  return out.highlight;
}

HighlightSample HighlightEvaluator::sampleOnPlane(Vec3 localLight, Vec2 planePoint) const {
  HighlightSample out;
  out.weights = blender_.weights(localLight);
  out.dominant = out.weights.dominant();
  out.plane.x = planePoint.x;
  out.plane.y = planePoint.y;
  out.plane.radius = glm::length(planePoint);
  out.plane.z = std::sqrt(std::max(0.0, 1.0 - out.plane.radius * out.plane.radius));
  out.plane.theta = out.plane.radius > 0 ? wrapAngle(std::atan2(planePoint.y, planePoint.x)) : 0;
  out.fade = 1;
  shadeOnPlane(out, true);
  return out;
}

ShadingInputs withTangentRotation(const Scene& scene, ShadingInputs in) {
  if (scene.tangentRotation != 0) {
    const Vec3 n = safeNormalize(in.normal, Vec3(0, 0, 1));
    in.tangent = rotateAbout(in.tangent, n, scene.tangentRotation * kPi / 180.0);
  }
  return in;
}

Rgb shade(const Scene& scene, const HighlightEvaluator& evaluator, const ShadingInputs& original) {
  const ShadingInputs in = withTangentRotation(scene, original);
  Rgb total(0);
  const Vec3 normal = safeNormalize(in.normal, Vec3(0, 0, 1));
  for (const DirectionalLight& light : scene.lights) {
    ShadingInputs perLight = in;
    perLight.light = light.direction;
    const Vec3 l = safeNormalize(light.direction, normal);
    const double nDotL = std::max(glm::dot(normal, l), 0.0);
    total += light.color * (scene.diffuse * nDotL + evaluator.highlight(perLight));
  }
  return total;
}

}  // namespace glint
