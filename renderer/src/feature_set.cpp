#include "glint/renderer/feature_set.h"

#include <algorithm>
#include <sstream>

#include "glint/core/blend.h"
#include "glint/core/layer_storage.h"
#include "glint/core/polar_curve.h"

namespace glint::renderer {

namespace {

const char* viewName(ViewCode v) {
  switch (v) {
    case ViewCode::Model:
      return "model";
    case ViewCode::Plane:
      return "plane";
    case ViewCode::GBuffer:
      return "gbuffer";
    case ViewCode::Baseline:
      return "baseline";
    case ViewCode::Prepass:
      return "prepass";
  }
  return "?";
}

const char* blendName(BlendCode b) {
  switch (b) {
    case BlendCode::Single:
      return "single";
    case BlendCode::Canonical:
      return "canonical";
    case BlendCode::General:
      return "general";
  }
  return "?";
}

}  // namespace

FeatureSet featuresOf(const Document& doc, const RenderKnobs& knobs) {
  const Highlight& h = doc.highlight;
  FeatureSet f;
  f.view = knobs.view;
  f.curve = knobs.curve;
  f.configCount = static_cast<int>(h.configs.size());
  std::vector<Vec3> keys;
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    const Configuration& c = h.configs[k];
    keys.push_back(c.key);
    if (c.parameterisation == Parameterisation::Cartesian) f.cartesianMask |= 1u << k;
  }
  // Core's sources (layer_storage.h): what is textured, and whether any layer is described.
  const LayerStorage layout = fullLayerStorage(h, knobs.describedLayers);
  f.colorTextured =
      layout.channels == LayerChannels::Color || layout.channels == LayerChannels::ColorIntensity;
  f.intensityTextured = layout.channels == LayerChannels::Intensity ||
                        layout.channels == LayerChannels::ColorIntensity;
  f.describedLayers = layout.anyDescribed();
  switch (KeyBlender(keys).mode()) {
    case BlendMode::Single:
      // Several keys closer than kKeyMergeAngle share one weight (blend.h): the general code
      // shares it out.
      f.blend = h.configs.size() > 1 ? BlendCode::General : BlendCode::Single;
      break;
    case BlendMode::Canonical:
      f.blend = BlendCode::Canonical;
      break;
    case BlendMode::Arc:
    case BlendMode::Triangulated:
      f.blend = BlendCode::General;
      break;
  }
  f.diffuse = doc.scene.diffuse != Rgb(0);
  f.lightCount = static_cast<int>(doc.scene.lights.size());
  f.uniformAngles = anglesAreUniform(h.angles);
  return canonical(f);
}

FeatureSet canonical(FeatureSet f) {
  if (f.view == ViewCode::GBuffer || f.view == ViewCode::Baseline || f.view == ViewCode::Prepass) {
    // No highlight drawn: every highlight feature is irrelevant. The prepass keeps what its
    // diffuse term needs (the lights, diffuse on or off).
    const ViewCode view = f.view;
    const int lights = f.lightCount;
    const bool diffuse = f.diffuse;
    const bool fromSurfaces = f.fromSurfaces;
    f = FeatureSet{};
    f.view = view;
    f.lightCount = view == ViewCode::GBuffer ? 1 : lights;
    if (view == ViewCode::Prepass) {
      f.diffuse = diffuse;
      f.fromSurfaces = fromSurfaces;
    }
    return f;
  }
  if (f.view == ViewCode::Plane) {
    f.diffuse = false;
    f.lightCount = 1;
    f.fromSurfaces = false;
  }
  if (f.blend == BlendCode::Single) f.configCount = 1;
  const std::uint32_t all = f.configCount >= 32 ? ~0u : (1u << f.configCount) - 1;
  f.cartesianMask &= all;
  return f;
}

bool isValid(const FeatureSet& f) {
  if (f.configCount < 1 || f.configCount > kMaxConfigurations) return false;
  if (f.blend == BlendCode::Single && f.configCount != 1) return false;
  if (f.blend == BlendCode::Canonical && f.configCount != 3) return false;
  if (f.blend == BlendCode::General && f.configCount < 2) return false;
  if (f.lightCount < 1 || f.lightCount > kMaxLights) return false;
  if ((f.cartesianMask >> f.configCount) != 0) return false;
  return canonical(f) == f;
}

std::string describe(const FeatureSet& f) {
  std::ostringstream s;
  s << viewName(f.view) << '/' << blendName(f.blend) << '/'
    << (f.curve == CurveCode::Exact ? "exact" : "lut") << "/c" << f.configCount << "/cart"
    << f.cartesianMask << "/ct" << f.colorTextured << "/it" << f.intensityTextured << "/d"
    << f.diffuse << "/l" << f.lightCount << "/u" << f.uniformAngles;
  if (f.describedLayers) s << "/v1";
  if (f.fromSurfaces) s << "/s1";
  return s.str();
}

ShaderVariant variantOf(const FeatureSet& f) {
  ShaderVariant v;
  v.view = f.view;
  v.blend = f.blend;
  v.curve = f.curve;
  v.colorTextured = f.colorTextured;
  v.intensityTextured = f.intensityTextured;
  v.describedLayers = f.describedLayers;
  v.diffuse = f.diffuse;
  v.severalLights = f.lightCount > 1;
  v.uniformAngles = f.uniformAngles;
  v.fromSurfaces = f.fromSurfaces;
  // A described layer is evaluated at the lookup's layer-space point: it needs the lookup too.
  if (f.colorTextured || f.intensityTextured || f.describedLayers) {
    const std::uint32_t all = f.configCount >= 32 ? ~0u : (1u << f.configCount) - 1;
    v.lookup = f.cartesianMask == 0     ? LayerLookup::Polar
               : f.cartesianMask == all ? LayerLookup::Cartesian
                                        : LayerLookup::Mixed;
  }
  return v;
}

std::vector<ShaderVariant> enumerateShaderVariants() {
  // Counts 1, 2 and 3 with masks none, first and all reach every lookup of every blend code;
  // larger counts and other masks map onto the same variants (the feature-set tests prove it).
  std::vector<ShaderVariant> out;
  for (ViewCode view :
       {ViewCode::Model, ViewCode::Plane, ViewCode::GBuffer, ViewCode::Baseline, ViewCode::Prepass})
    for (BlendCode blend : {BlendCode::Single, BlendCode::Canonical, BlendCode::General})
      for (CurveCode curve : {CurveCode::Exact, CurveCode::Lut})
        for (int configs = 1; configs <= 3; ++configs)
          for (std::uint32_t mask : {0u, 1u, (1u << configs) - 1})
            for (int textured = 0; textured < 8; ++textured)
              for (bool uniform : {true, false})
                for (int lights : {1, 2})
                  for (bool diffuse : {true, false})
                    for (bool fromSurfaces : {false, true}) {
                      FeatureSet f;
                      f.view = view;
                      f.blend = blend;
                      f.curve = curve;
                      f.configCount = configs;
                      f.cartesianMask = mask;
                      f.colorTextured = textured & 1;
                      f.intensityTextured = textured & 2;
                      f.describedLayers = textured & 4;
                      f.uniformAngles = uniform;
                      f.lightCount = lights;
                      f.diffuse = diffuse;
                      f.fromSurfaces = fromSurfaces;
                      const FeatureSet c = canonical(f);
                      if (!isValid(c)) continue;
                      const ShaderVariant v = variantOf(c);
                      if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
                    }
  return out;
}

std::string cacheKey(const ShaderVariant& v) {
  static constexpr const char* kLookupNames[] = {"none", "polar", "cartesian", "mixed"};
  std::ostringstream s;
  s << viewName(v.view) << '/' << blendName(v.blend) << '/'
    << (v.curve == CurveCode::Exact ? "exact" : "lut") << '/'
    << kLookupNames[static_cast<int>(v.lookup)] << "/ct" << v.colorTextured << "/it"
    << v.intensityTextured << "/d" << v.diffuse << (v.severalLights ? "/l+" : "/l1") << "/u"
    << v.uniformAngles;
  if (v.describedLayers) s << "/v1";
  if (v.fromSurfaces) s << "/s1";
  return s.str();
}

std::string shaderDefines(const ShaderVariant& v) {
  // A fixed configuration count is a constant; General's is the uniform uConfigCount.
  const int configCapacity = v.blend == BlendCode::Single      ? 1
                             : v.blend == BlendCode::Canonical ? 3
                                                               : kMaxConfigurations;
  std::ostringstream s;
  s << "#define GLINT_VIEW_MODEL " << (v.view == ViewCode::Model) << "\n"
    << "#define GLINT_VIEW_PLANE " << (v.view == ViewCode::Plane) << "\n"
    << "#define GLINT_VIEW_GBUFFER " << (v.view == ViewCode::GBuffer) << "\n"
    << "#define GLINT_VIEW_BASELINE " << (v.view == ViewCode::Baseline) << "\n"
    << "#define GLINT_VIEW_PREPASS " << (v.view == ViewCode::Prepass) << "\n"
    << "#define GLINT_HAS_HIGHLIGHT " << (v.view == ViewCode::Model || v.view == ViewCode::Plane)
    << "\n"
    << "#define GLINT_BLEND_SINGLE " << (v.blend == BlendCode::Single) << "\n"
    << "#define GLINT_BLEND_CANONICAL " << (v.blend == BlendCode::Canonical) << "\n"
    << "#define GLINT_BLEND_GENERAL " << (v.blend == BlendCode::General) << "\n"
    << "#define GLINT_CURVE_LUT " << (v.curve == CurveCode::Lut) << "\n"
    << "#define GLINT_CONFIGS " << configCapacity << "\n"
    << "#define GLINT_CONFIG_COUNT "
    << (v.blend == BlendCode::General ? "uConfigCount" : "GLINT_CONFIGS") << "\n"
    << "#define GLINT_ANY_CARTESIAN "
    << (v.lookup == LayerLookup::Cartesian || v.lookup == LayerLookup::Mixed) << "\n"
    << "#define GLINT_ANY_POLAR "
    << (v.lookup == LayerLookup::Polar || v.lookup == LayerLookup::Mixed) << "\n"
    << "#define GLINT_COLOR_TEXTURED " << v.colorTextured << "\n"
    << "#define GLINT_INTENSITY_TEXTURED " << v.intensityTextured << "\n"
    << "#define GLINT_DESCRIBED_LAYERS " << v.describedLayers << "\n"
    << "#define GLINT_DIFFUSE " << v.diffuse << "\n"
    << "#define GLINT_LIGHTS " << (v.severalLights ? kMaxLights : 1) << "\n"
    << "#define GLINT_LIGHT_COUNT " << (v.severalLights ? "uLightCount" : "GLINT_LIGHTS") << "\n"
    << "#define GLINT_UNIFORM_ANGLES " << v.uniformAngles << "\n"
    << "#define GLINT_FROM_SURFACES " << v.fromSurfaces << "\n";
  return s.str();
}

}  // namespace glint::renderer
