#include "glint/renderer/program_source.h"

#include <algorithm>
#include <cmath>

#include "glint/core/types.h"
#include "shader_sources.h"

namespace glint::renderer {

namespace {

std::string stage(const char* path, const std::string& defines) {
  const std::string_view text = shaderText(path);
  if (text.empty()) return {};
  // #line 1 1: compiler messages count the file's own lines, as source-string 1.
  return "#version 430 core\n" + defines + "#line 1 1\n" + std::string(text);
}

}  // namespace

ProgramSource programSource(const ShaderVariant& variant) {
  const std::string defines = shaderDefines(variant);
  ProgramSource out;
  // The plane view and the model view shaded from surfaces are full-screen triangles.
  const bool fullScreen = variant.view == ViewCode::Plane || variant.fromSurfaces;
  out.vertexPath = fullScreen ? "shaders/plane.vert" : "shaders/mesh.vert";
  out.vertex = stage(out.vertexPath.c_str(), defines);
  out.fragmentPath = "shaders/highlight.frag";
  out.fragment = stage(out.fragmentPath.c_str(), defines);
  return out;
}

std::vector<UniformValue> documentUniforms(const GpuHighlight& packed, const FeatureSet& f,
                                           const Scene& scene) {
  std::vector<UniformValue> out;
  auto indexed = [](const char* name, std::size_t i) {
    return std::string(name) + "[" + std::to_string(i) + "]";
  };
  out.push_back({"uDiffuse", "vec3", {scene.diffuse.x, scene.diffuse.y, scene.diffuse.z}});
  out.push_back(
      {"uBackground", "vec3", {scene.background.x, scene.background.y, scene.background.z}});
  out.push_back({"uPointCount", "int", {static_cast<double>(packed.pointCount)}});
  out.push_back({"uMaxCurveRadius", "float", {packed.maxCurveRadius}});
  const double rotation = scene.tangentRotation * kPi / 180.0;
  out.push_back({"uTangentRotation", "vec2", {std::cos(rotation), std::sin(rotation)}});
  out.push_back({"uLutSize", "int", {static_cast<double>(packed.lutSize)}});
  const ShaderVariant variant = variantOf(f);
  if (variant.blend == BlendCode::General)
    out.push_back({"uConfigCount", "int", {static_cast<double>(f.configCount)}});
  if (variant.lookup == LayerLookup::Mixed)
    out.push_back({"uCartesianMask", "uint", {static_cast<double>(f.cartesianMask)}});
  for (int k = 0; k < packed.configCount && k < f.configCount; ++k) {
    const glm::vec4 c = packed.constantLayers[static_cast<std::size_t>(k)];
    out.push_back(
        {indexed("uConstantLayer", static_cast<std::size_t>(k)), "vec4", {c.x, c.y, c.z, c.w}});
  }
  // Where each configuration's layers come from (gpu_data.h layerSources). Without the vector
  // path the layout is one slice per configuration, both layers from it where textured.
  for (int k = 0; k < packed.configCount && k < f.configCount; ++k) {
    const glm::ivec4 s =
        variant.describedLayers && static_cast<std::size_t>(k) < packed.layerSources.size()
            ? packed.layerSources[static_cast<std::size_t>(k)]
            : glm::ivec4(k, -1, -1, 0);
    out.push_back({indexed("uLayerSource", static_cast<std::size_t>(k)),
                   "ivec4",
                   {static_cast<double>(s.x), static_cast<double>(s.y), static_cast<double>(s.z),
                    static_cast<double>(s.w)}});
  }
  for (std::size_t k = 0; k < 3; ++k)
    out.push_back(
        {indexed("uCanonicalAxis", k), "int", {static_cast<double>(packed.canonicalAxis[k])}});
  if (f.blend == BlendCode::General) {
    for (std::size_t k = 0; k < packed.keyProjected.size(); ++k)
      out.push_back({indexed("uKeyProjected", k),
                     "vec2",
                     {packed.keyProjected[k].x, packed.keyProjected[k].y}});
    for (std::size_t k = 0; k < packed.keyGroup.size(); ++k) {
      out.push_back({indexed("uKeyGroup", k), "int", {static_cast<double>(packed.keyGroup[k])}});
      out.push_back({indexed("uKeyShare", k), "float", {packed.keyShare[k]}});
    }
    const std::size_t tris = std::min<std::size_t>(packed.triangles.size(), kMaxBlendTriangles);
    const std::size_t edges = std::min<std::size_t>(packed.hullEdges.size(), kMaxBlendTriangles);
    out.push_back({"uTriangleCount", "int", {static_cast<double>(tris)}});
    out.push_back({"uHullEdgeCount", "int", {static_cast<double>(edges)}});
    for (std::size_t t = 0; t < tris; ++t) {
      const auto& tri = packed.triangles[t];
      out.push_back({indexed("uTriangles", t),
                     "ivec3",
                     {static_cast<double>(tri[0]), static_cast<double>(tri[1]),
                      static_cast<double>(tri[2])}});
    }
    for (std::size_t e = 0; e < edges; ++e) {
      const auto& edge = packed.hullEdges[e];
      out.push_back({indexed("uHullEdges", e),
                     "ivec2",
                     {static_cast<double>(edge[0]), static_cast<double>(edge[1])}});
    }
  }
  return out;
}

}  // namespace glint::renderer
